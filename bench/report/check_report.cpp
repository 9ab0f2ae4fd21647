#include "bench/report/check_report.hpp"

#include <fmt/format.h>

#include <cmath>

#include "bench/report/regression_check.hpp"

namespace otsimu::bench {

// Numbers as an ostream writes them by default (%g).
CheckReport check_report(const Json& summary, const Json& baseline, double tolerance, const std::string& baseline_file,
                         bool quiet) {
  CheckReport r;
  std::size_t compared = 0;
  const auto fails = check_against(summary, baseline, tolerance, compared);
  if (!fails.empty()) {
    for (const auto& f : fails) {
      if (std::isnan(f.value))
        r.text += fmt::format("otsimu bench: regression: {}: {} is not a number (the baseline has {:g})\n", f.where,
                              f.metric, f.baseline);
      else
        r.text += fmt::format("otsimu bench: regression: {}: {} = {:g} is worse than the baseline {:g} allows ({:g})\n",
                              f.where, f.metric, f.value, f.baseline, f.allowed);
    }
    return r;
  }
  if (compared == 0) {
    r.text = fmt::format("otsimu bench: check: no figure of this run could be compared with {} (no matching variant or "
                         "filter with a number in the baseline)\n",
                         baseline_file);
    return r;
  }
  r.passed = true;
  if (!quiet) r.text = fmt::format("check: no figure worse than {} allows\n", baseline_file);
  return r;
}

}  // namespace otsimu::bench
