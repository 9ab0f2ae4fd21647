// `otsimu bench --check BASELINE.json` (bench/report/regression_check.hpp): a hostile baseline against a
// real summary (bench/baselines/paper.json of the source tree stands for the run's summary.json).
// Documented errors: otsimu::JsonParseError (the file) and std::invalid_argument (not a usable
// baseline), as cmd_bench.cpp handles them.
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "bench/io/json.hpp"
#include "bench/report/regression_check.hpp"
#include "fuzz/fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace otsimu;
  static const Json current = load_json_file(OTSIMU_SOURCE_DIR "/bench/baselines/paper.json");
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const Json& s : current.at("scenarios")) n.push_back(s.at("name").get<std::string>());
    return n;
  }();
  try {
    const Json baseline = parse_json(fuzz::as_text(data, size), "baseline.json");
    bench::check_baseline_usable(baseline, "baseline.json", names);
    std::size_t compared = 0;
    const std::vector<bench::CheckFailure> fails = bench::check_against(current, baseline, 0.05, compared);
    if (fails.size() > compared) fuzz::finding("more failures than figures compared");
    for (const auto& f : fails)
      if (std::isfinite(f.value) && f.value <= f.allowed) fuzz::finding("a failure within the allowed value");
  } catch (const JsonParseError&) {
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
