#pragma once
// `otsimu bench --check BASELINE`: the figures of a run's summary.json against a baseline's.
#include <cstddef>
#include <string>
#include <vector>

#include "bench/io/json.hpp"

namespace otsimu::bench {

struct CheckFailure {
  std::string where, metric;
  double value, baseline, allowed;  // value NaN: the figure is not a number
};

// Every figure of `current` that the baseline also has and that got worse than allowed, or that
// is not a number (NaN, written as null) where the baseline has one: a NaN never passes.
// Lower is better for all figures checked. `compared` counts the figures compared; 0 means the
// check compared nothing and must not pass either.
std::vector<CheckFailure> check_against(const Json& current, const Json& baseline, double tolerance,
                                        std::size_t& compared);

// Before a run: the baseline is a summary.json with scenarios, one of them among `scenario_names`.
// std::invalid_argument naming `file` otherwise.
void check_baseline_usable(const Json& baseline, const std::string& file,
                           const std::vector<std::string>& scenario_names);

// The headline figures of a summary (scenarios[].variants[].filters.<f>.divergence_rate_deg_s
// mean / p95 and tip_error_mm mean) that are not numbers, as "scenario / label: filter.figure".
std::vector<std::string> nan_figures(const Json& summary);

}  // namespace otsimu::bench
