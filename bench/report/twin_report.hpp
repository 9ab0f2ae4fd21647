#pragma once
// `otsimu twin`'s reports: summary.json's entries, the table on stdout, the figure.
#include <filesystem>
#include <string>
#include <vector>

#include "bench/io/json.hpp"
#include "bench/report/plot.hpp"
#include "bench/studies/twin.hpp"

namespace otsimu::bench {

// summary.json's entry for one variant and its one-line verdicts.
Json twin_variant_json(const TwinVariantResult& v);
// The table on stdout: per variant and filter the real figure, the twin's 5 %/median/95 % and
// whether the real figure is in the band; the ratios below.
std::string twin_table(const std::vector<TwinVariantResult>& variants);
// plots/twin<ext>: per filter, each variant's draws as dots and their band, the real figure as a line.
void plot_twin(const std::vector<TwinVariantResult>& variants, const std::filesystem::path& path,
               plot::FigureFormat format);

}  // namespace otsimu::bench
