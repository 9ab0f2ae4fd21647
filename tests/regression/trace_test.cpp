// The traces behind the plots agree with the run's own metrics: the NIS per trace point adds up
// to the run's NIS (the consistency plots' bands are drawn from those counts).
#include <catch2/catch.hpp>

#include <cmath>
#include <string>

#include "bench/eval/runner.hpp"
#include "bench/scenario/scenario.hpp"

using namespace otsimu;
using namespace otsimu::bench;

TEST_CASE("Trace NIS counts and means add up to the run's NIS", "[regression][traces]") {
  auto s = load_scenario(std::string(OTSIMU_SOURCE_DIR) + "/scenarios/paper/table5.yaml").front();
  s.calibration.source = CalibrationSpec::Source::kTruth;
  const VariantSetup setup = prepare_variant(s);
  RunTraces tr;
  const RunMetrics rm = run_once(s, setup, 1, &tr);
  REQUIRE(tr.nis_count.size() == s.filters.size());
  for (std::size_t fi = 0; fi < s.filters.size(); ++fi) {
    const FilterRunMetrics& m = rm.filters[fi];
    REQUIRE(tr.nis_count[fi].size() == tr.t_s.size());
    REQUIRE(tr.nis[fi].size() == tr.t_s.size());
    std::int64_t n = 0;
    double sum = 0;
    for (std::size_t k = 0; k < tr.t_s.size(); ++k) {
      n += tr.nis_count[fi][k];
      if (tr.nis_count[fi][k] > 0) sum += static_cast<double>(tr.nis[fi][k]) * tr.nis_count[fi][k];
      else CHECK(std::isnan(tr.nis[fi][k]));
    }
    INFO(s.filters[fi].name << ": " << n << " updates on the trace grid, " << m.nis_count << " in the run");
    // Updates after the last grid point (at most one 10 Hz step of 20 Hz frames) are not on it.
    CHECK(n <= m.nis_count);
    CHECK(n >= m.nis_count - 2);
    if (n > 0) CHECK(sum / static_cast<double>(n) == Approx(m.nis_mean).epsilon(0.02));
  }
}
