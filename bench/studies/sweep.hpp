#pragma once
// Reports of a parameter sweep (`otsimu sweep`, a grid of variants): for each swept key, the
// divergence rate and tip error of every filter against that key's values, each value's figure
// the mean over the variants that have it (the other keys' values; a full grid is balanced).
// Computed from the variants' per-run metrics only, so a merge of shards reports the same.
#include <filesystem>
#include <string>
#include <vector>

#include "bench/io/json.hpp"
#include "bench/report/report.hpp"

namespace otsimu::bench {

// {key: [{value, variants, filters: {name: {divergence_rate_deg_s: {mean, p95}, tip_error_mm: {mean}}}}]}
// over the keys every variant sweeps (first variant's order); empty object for fewer than 2 variants.
Json sweep_json(const std::vector<TrackingVariantResult>& variants);
// The same as a table per key, for stdout.
std::string sweep_table(const std::vector<TrackingVariantResult>& variants);
// plots/sweep_<scenario>_<key>.png (or .pdf, .svg): divergence rate (top) and tip error (bottom)
// against the key.
void plot_sweep(const std::vector<TrackingVariantResult>& variants, const std::filesystem::path& dir,
                std::vector<std::filesystem::path>* written, plot::FigureFormat format);

}  // namespace otsimu::bench
