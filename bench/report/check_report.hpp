#pragma once
// What `otsimu bench --check BASELINE` tells (regression_check.hpp does the comparison): a line
// per figure worse than the baseline allows, or that nothing could be compared, or that all passed.
#include <string>

#include "bench/io/json.hpp"

namespace otsimu::bench {

struct CheckReport {
  bool passed = false;
  std::string text;  // for stderr, "otsimu bench: regression: ..." lines
};

// `baseline_file` names the baseline in the text; `quiet` leaves out the line of a passed check.
CheckReport check_report(const Json& summary, const Json& baseline, double tolerance, const std::string& baseline_file,
                         bool quiet);

}  // namespace otsimu::bench
