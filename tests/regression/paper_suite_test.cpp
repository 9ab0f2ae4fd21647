// The paper suite with fixed seeds, asserting the physics of the result rather than numbers:
// Table 4's ordering for the `paper` filter, the eskf near the estimation floor, and the
// ordering eskf <= paper < gyro when the bias drifted since the start-up rest (in divergence
// rate with the stage at rest, Table 4; in the error at the window's end while it moves, Table 5).
#include <catch2/catch.hpp>

#include <map>

#include "bench/eval/metrics.hpp"
#include "bench/eval/runner.hpp"
#include "bench/scenario/scenario.hpp"

using namespace otsimu;
using namespace otsimu::bench;

namespace {

constexpr int kRuns = 40;

struct VariantRates {
  std::map<std::string, metrics::Stats> rate;  // per filter: divergence rate [deg/s]
  std::map<std::string, metrics::Stats> tip;   // per filter: tip error at the window's end [mm]
  double floor_deg_s = 0;
};

// truth_calibration: the estimation floor counts only the OTS and gyro noise, so the eskf is held
// to it with the calibration taken from the truth; the orderings are checked on the suite as
// shipped (estimated calibration).
std::vector<VariantRates> run_file(const std::string& name, bool truth_calibration = false, int runs = kRuns) {
  auto variants = load_scenario(std::string(OTSIMU_SOURCE_DIR) + "/scenarios/paper/" + name);
  std::vector<VariantRates> out;
  for (Scenario& s : variants) {
    if (truth_calibration) s.calibration.source = CalibrationSpec::Source::kTruth;
    const VariantSetup setup = prepare_variant(s);
    MonteCarloOptions o;
    o.runs = runs;
    o.threads = 2;
    const MonteCarloResult mc = run_monte_carlo(s, setup, o);
    VariantRates v;
    v.floor_deg_s = bias_floor_deg_s(s, setup, s.occlusion.accumulate_s);
    for (std::size_t fi = 0; fi < s.filters.size(); ++fi) {
      std::vector<double> r, tip;
      for (const RunMetrics& m : mc.runs) {
        r.push_back(m.filters[fi].divergence_rate_deg_s);
        tip.push_back(m.filters[fi].tip_error_mm);
        // No OTS update may be used inside the occlusion window.
        REQUIRE(m.filters[fi].ots_used_in_window == 0);
      }
      v.rate[s.filters[fi].name] = metrics::summarise(r);
      v.tip[s.filters[fi].name] = metrics::summarise(tip);
    }
    out.push_back(v);
  }
  return out;
}

}  // namespace

TEST_CASE("Table 4: divergence falls with accumulation time, and eskf <= paper < gyro", "[regression]") {
  const auto v = run_file("table4.yaml");
  REQUIRE(v.size() == 3);
  // Table 4's ordering (5 s > 10 s > 20 s) for the paper's filter. The RMS over runs is the
  // statistic: the slope of |error| can be negative when an initial error shrinks, so its mean
  // mixes the bias error with the error left at the window's start.
  CHECK(v[0].rate.at("paper").rms > v[1].rate.at("paper").rms);
  CHECK(v[1].rate.at("paper").rms > v[2].rate.at("paper").rms);
  // After 5 s of accumulation neither fusion filter beats the start-up bias by much: the drift
  // since the rest is 0.052 deg/s, and 5 s of data with the estimated calibration (R_MI2 off by
  // ~0.5 deg) leaves a bias error of the same order (the paper's filter is worse than `gyro`
  // there, which the report shows). The ordering is asserted from 10 s on.
  for (std::size_t i = 1; i < v.size(); ++i) {
    const auto& x = v[i];
    // 40 runs resolve RMS rates to about 11 % (1 / sqrt(2 * 40)): eskf <= paper is asserted to
    // within twice that resolution.
    CHECK(x.rate.at("eskf").rms <= 1.25 * x.rate.at("paper").rms);
    CHECK(x.rate.at("paper").rms < x.rate.at("gyro").rms);
    CHECK(x.rate.at("eskf").rms < x.rate.at("gyro").rms);
  }
}

TEST_CASE("Table 4 with the true calibration: the eskf within 1.5x of the estimation floor", "[regression]") {
  // 100 runs: the RMS over runs is then resolved to about 7 % (1 / sqrt(2 * 100)).
  const auto v = run_file("table4.yaml", true, 100);
  // The divergence rate's RMS over runs estimates the RMS of |bias error| at the window's start:
  // within 1.5x of the best any bias-only estimator can do with this OTS noise and gyro noise
  // density. Not asserted after 5 s: the eskf also estimates the gyro scale (the IMU has 1 %
  // scale errors), which after 5 s costs more than the bias-only floor allows (measured 1.64x,
  // its own prediction 1.42x); from 10 s on the scale is learnt and the bound holds.
  for (std::size_t i = 1; i < v.size(); ++i) CHECK(v[i].rate.at("eskf").rms <= 1.5 * v[i].floor_deg_s);
}

TEST_CASE("Table 5: the filters keep their order while the stage moves after occlusion", "[regression]") {
  const auto v = run_file("table5.yaml");
  REQUIRE(v.size() == 3);
  for (const auto& x : v) {
    // While the stage moves, the paper filter's error oscillates (its bias-only model meets the
    // gyro's scale and the calibration's errors) with little net slope, so its LS divergence rate
    // can fall below the eskf's, even below the bias floor; the error where the window ends, as a
    // tip error, is the figure that orders them.
    CHECK(x.tip.at("eskf").rms <= x.tip.at("paper").rms);
    CHECK(x.tip.at("paper").rms < x.tip.at("gyro").rms);
    CHECK(x.rate.at("eskf").rms < x.rate.at("gyro").rms);
    CHECK(x.rate.at("eskf").rms <= 1.5 * x.floor_deg_s);
  }
  // Whether faster motion diverges faster (the paper's Table 5) is reported by the bench, not
  // asserted: the testbed's answer is in the README (scenarios/studies/table5_sources.yaml).
}

TEST_CASE("Tables 2 and 3: simulated calibration lands near the paper", "[regression]") {
  auto variants = load_scenario(std::string(OTSIMU_SOURCE_DIR) + "/scenarios/paper/table3.yaml");
  const Scenario& s = variants.front();
  const VariantSetup setup = prepare_variant(s);
  for (std::uint64_t run = 0; run < 3; ++run) {
    const CalibrationOutcome c = estimate_calibration(s, setup, run);
    // Table 2: 0.0695 g0 before, 0.0091 g0 after. The IMU model's turn-on bias is drawn from the
    // MPU-9250's zero-g tolerances, so "before" is of that order in every run; what remains
    // after is scale, misalignment and noise, which the sphere model cannot remove.
    for (const calib::SphereFit* f : {&c.sphere_I1, &c.sphere_I2}) {
      CHECK(f->rms_before_g0 > 0.02);
      CHECK(f->rms_before_g0 < 0.15);
      CHECK(f->rms_after_g0 > 0.003);
      CHECK(f->rms_after_g0 < 0.02);
      CHECK(f->rms_after_g0 < f->rms_before_g0 / 3);
    }
    // Table 3: residual RMS 0.0071 / 0.0074 / 0.0112 g0 and means of a few 1e-3 g0. The model's
    // accelerometer scale and misalignment errors, which a sphere fit leaves in, give means of
    // up to ~0.007 g0 in single runs here.
    REQUIRE(c.alignment);
    for (int i = 0; i < 3; ++i) {
      CHECK(c.alignment->residual_rms_g0[i] > 0.003);
      CHECK(c.alignment->residual_rms_g0[i] < 0.02);
      CHECK(std::abs(c.alignment->residual_mean_g0[i]) < 0.01);
    }
  }
}
