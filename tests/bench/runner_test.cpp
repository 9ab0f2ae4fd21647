// bench/eval/runner: the Monte Carlo harness. Results are indexed by run and depend only on
// (scenario, seed, run): the same for any thread count, for a run made alone or inside a batch,
// and for a variant whether or not other variants ran before it. parallel_runs' contract, and the
// filter settings derived from a scenario. Uses tests/cli/data/sweep_small.yaml (truth
// calibration, 9 s runs: a fraction of a second per variant) and
// tests/cli/data/replay_estimated.yaml (a 12-pose calibration sequence estimated per run).
#include <catch2/catch.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <stdexcept>
#include <vector>

#include "bench/eval/runner.hpp"
#include "bench/scenario/scenario.hpp"

using namespace otsimu;
using namespace otsimu::bench;

namespace {

const std::filesystem::path kSmall = std::filesystem::path(OTSIMU_SOURCE_DIR) / "tests/cli/data/sweep_small.yaml";
const std::filesystem::path kEstimated = std::filesystem::path(OTSIMU_SOURCE_DIR) / "tests/cli/data/replay_estimated.yaml";

// Bit-for-bit equality of doubles, NaN equal to NaN (a metric without a value).
bool same(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

bool same(const FilterRunMetrics& a, const FilterRunMetrics& b) {
  return same(a.divergence_rate_deg_s, b.divergence_rate_deg_s) && same(a.end_rate_deg_s, b.end_rate_deg_s) &&
         same(a.end_error_deg, b.end_error_deg) && same(a.tip_error_mm, b.tip_error_mm) &&
         same(a.rms_visible_deg, b.rms_visible_deg) && same(a.predicted_rate_deg_s, b.predicted_rate_deg_s) &&
         same(a.nees_theta_start, b.nees_theta_start) && same(a.nees_theta_end, b.nees_theta_end) &&
         same(a.nees_bias_start, b.nees_bias_start) && same(a.nis_mean, b.nis_mean) && a.nis_count == b.nis_count &&
         a.ots_used_in_window == b.ots_used_in_window && a.diagnostics.ots_accepted == b.diagnostics.ots_accepted &&
         a.diagnostics.ots_gated == b.diagnostics.ots_gated && a.diagnostics.predictions == b.diagnostics.predictions;
}

bool same(const Vec3& a, const Vec3& b) { return std::memcmp(a.data(), b.data(), sizeof(double) * 3) == 0; }
bool same(const Quat& a, const Quat& b) { return std::memcmp(a.coeffs().data(), b.coeffs().data(), sizeof(double) * 4) == 0; }

bool same(const TruthSample& a, const TruthSample& b) {
  return a.t_ns == b.t_ns && same(a.q_OM, b.q_OM) && same(a.p_OM_O, b.p_OM_O) && same(a.q_OI1, b.q_OI1) &&
         same(a.q_OI2, b.q_OI2) && same(a.omega_I1_I1, b.omega_I1_I1) && same(a.omega_I2_I2, b.omega_I2_I2) &&
         same(a.f_I1_I1, b.f_I1_I1) && same(a.f_I2_I2, b.f_I2_I2) && same(a.p_OT_O, b.p_OT_O) &&
         same(a.stage_angle_rad, b.stage_angle_rad) && a.sphere_visible_mask == b.sphere_visible_mask;
}

bool same(const RunMetrics& a, const RunMetrics& b) {
  if (a.run != b.run || a.filters.size() != b.filters.size()) return false;
  for (std::size_t i = 0; i < a.filters.size(); ++i)
    if (!same(a.filters[i], b.filters[i])) return false;
  return same(a.rms_visible_raw_deg, b.rms_visible_raw_deg) &&
         same(a.ots_noise_about_stage_axis_deg, b.ots_noise_about_stage_axis_deg) &&
         same(a.gyro_bias_truth_change_deg_s, b.gyro_bias_truth_change_deg_s);
}

bool same(const RunTraces& a, const RunTraces& b) {
  return a.t_s == b.t_s && a.error_deg.size() == b.error_deg.size() &&
         std::equal(a.error_deg.begin(), a.error_deg.end(), b.error_deg.begin(),
                    [](const std::vector<float>& x, const std::vector<float>& y) {
                      return x.size() == y.size() && std::memcmp(x.data(), y.data(), x.size() * sizeof(float)) == 0;
                    });
}

// The loaded variants and their setups, made once for the file's cases.
struct Small {
  std::vector<Scenario> variants = load_scenario(kSmall);
  std::vector<VariantSetup> setups;
  Small() {
    for (const Scenario& s : variants) setups.push_back(prepare_variant(s, setups.empty() ? nullptr : &setups.back()));
  }
};
const Small& small() {
  static const Small s;
  return s;
}

}  // namespace

TEST_CASE("parallel_runs calls each index once on any thread count and serialises progress", "[bench][runner]") {
  for (int threads : {1, 2, 5, 40}) {
    std::vector<std::atomic<int>> calls(17);
    std::vector<int> progress;
    const bool complete = parallel_runs(
        17, threads, [&](int i) { ++calls[static_cast<std::size_t>(i)]; },
        [&](int done, int total) {
          CHECK(total == 17);
          progress.push_back(done);  // serialised: no lock needed here
        });
    INFO(threads << " threads");
    CHECK(complete);
    for (const auto& c : calls) CHECK(c.load() == 1);
    REQUIRE(progress.size() == 17);
    for (std::size_t k = 0; k < progress.size(); ++k) CHECK(progress[k] == static_cast<int>(k) + 1);
  }
}

TEST_CASE("parallel_runs stops when asked and rethrows a body's exception after joining", "[bench][runner]") {
  std::atomic<int> ran{0};
  const bool complete = parallel_runs(
      100, 2, [&](int) { ++ran; }, {}, [&] { return ran.load() >= 5; });
  CHECK_FALSE(complete);
  CHECK(ran.load() >= 5);
  CHECK(ran.load() < 100);
  std::atomic<int> after{0};
  CHECK_THROWS_WITH(parallel_runs(
                        50, 3,
                        [&](int i) {
                          if (i == 7) throw std::runtime_error("run 7 failed");
                          ++after;
                        }),
                    "run 7 failed");
  CHECK(after.load() < 50);
  CHECK(parallel_runs(0, 4, [](int) { FAIL("no index to run"); }));
}

TEST_CASE("run_monte_carlo gives the same results on 1 and 3 threads and for a run made alone", "[bench][runner]") {
  const Scenario& s = small().variants[0];
  const VariantSetup& setup = small().setups[0];
  MonteCarloOptions one;
  one.runs = 3;
  one.threads = 1;
  MonteCarloOptions three = one;
  three.threads = 3;
  const MonteCarloResult a = run_monte_carlo(s, setup, one);
  const MonteCarloResult b = run_monte_carlo(s, setup, three);
  REQUIRE(a.runs.size() == 3);
  REQUIRE(b.runs.size() == 3);
  CHECK_FALSE(a.interrupted);
  for (std::size_t r = 0; r < 3; ++r) {
    INFO("run " << r);
    CHECK(a.runs[r].run == r);
    REQUIRE(a.runs[r].filters.size() == s.filters.size());
    CHECK(same(a.runs[r], b.runs[r]));
    CHECK(same(a.traces[r], b.traces[r]));
    CHECK(std::isfinite(a.runs[r].filters[0].divergence_rate_deg_s));
    CHECK(a.runs[r].filters[0].ots_used_in_window == 0);  // the window hides every frame
  }
  // Runs differ from each other (their noise is drawn per run) ...
  CHECK_FALSE(same(a.runs[0].filters[0].divergence_rate_deg_s, a.runs[1].filters[0].divergence_rate_deg_s));
  // ... and run 2 is run 2 however it is made: alone, or as the first of a batch starting there.
  RunTraces traces;
  CHECK(same(run_once(s, setup, 2, &traces), a.runs[2]));
  CHECK(same(traces, a.traces[2]));
  MonteCarloOptions from_two = one;
  from_two.runs = 1;
  from_two.first_run = 2;
  const MonteCarloResult c = run_monte_carlo(s, setup, from_two);
  REQUIRE(c.runs.size() == 1);
  CHECK(same(c.runs[0], a.runs[2]));
}

TEST_CASE("A variant's runs do not depend on the other variants or on the seed of others", "[bench][runner]") {
  const Small& sm = small();
  REQUIRE(sm.variants.size() == 2);
  // The second variant prepared on its own (no previous setup to share) runs the same numbers
  // as when prepared after the first.
  const VariantSetup alone = prepare_variant(sm.variants[1]);
  const RunMetrics after_first = run_once(sm.variants[1], sm.setups[1], 0, nullptr);
  CHECK(same(run_once(sm.variants[1], alone, 0, nullptr), after_first));
  // The variants share the seed and the first 4 s of visible motion: their runs draw the same
  // noise, so the visible phase agrees while the windows (3 s and 5 s) differ.
  const RunMetrics first = run_once(sm.variants[0], sm.setups[0], 0, nullptr);
  CHECK(same(first.rms_visible_raw_deg, after_first.rms_visible_raw_deg));
  CHECK_FALSE(same(first.filters[0].end_error_deg, after_first.filters[0].end_error_deg));
  // Another root seed draws other noise.
  Scenario reseeded = sm.variants[0];
  reseeded.seed += 1;
  CHECK_FALSE(same(run_once(reseeded, sm.setups[0], 0, nullptr).rms_visible_raw_deg, first.rms_visible_raw_deg));
}

TEST_CASE("derive_filter_config takes the filters' noise from the scenario's sensors", "[bench][runner]") {
  const Scenario& s = small().variants[0];
  const VariantSetup& setup = small().setups[0];
  FilterSpec spec;
  spec.name = "eskf";
  spec.initial_gyro_bias_sigma_deg_s = 0.2;
  spec.gate_probability = 0.999;
  spec.tuning.gyro_noise_scale = 3.0;
  const FilterConfig c = derive_filter_config(s, spec, setup);
  CHECK(c.noise.gyroscope_noise_density == s.imu2.gyroscope_noise_density);
  CHECK(c.noise.accelerometer_noise_density ==
        std::max(s.imu1.accelerometer_noise_density, s.imu2.accelerometer_noise_density));
  REQUIRE(c.noise.ots_orientation_cov_rad2.has_value());
  CHECK(*c.noise.ots_orientation_cov_rad2 == setup.ots_cov_theta_O);
  CHECK(c.noise.tuning.gyro_noise_scale == 3.0);
  CHECK(c.initial_gyro_bias_sigma_rad_s == Approx(0.2 * kRadPerDeg));
  CHECK(c.eskf.gate_probability == 0.999);
  CHECK_FALSE(c.eskf.tilt.enabled);           // off unless the spec asks
  // Scale states when the IMU model has scale errors (the scenario's default gyro does), their
  // prior the model's sigma; a spec can turn them off.
  const double scale_sigma = s.imu2.gyro.scale_factor_sigma.maxCoeff() + s.imu2.gyro.scale_factor.cwiseAbs().maxCoeff();
  CHECK(c.eskf.estimate_gyro_scale == (scale_sigma > 0));
  if (scale_sigma > 0) CHECK(c.eskf.initial_gyro_scale_sigma == std::max(scale_sigma, 1e-4));
  FilterSpec no_scale = spec;
  no_scale.estimate_gyro_scale = false;
  CHECK_FALSE(derive_filter_config(s, no_scale, setup).eskf.estimate_gyro_scale);
  CHECK(c.eskf.history_capacity >= 64);
  // The OTS noise of the pose model (0.12 deg per axis) is what the setup predicts.
  CHECK(std::sqrt(setup.ots_cov_theta_O.trace() / 3.0) * kDegPerRad == Approx(0.12).epsilon(1e-6));
  // A latency the re-propagation history must cover: 0.5 s at 100 Hz, twice, plus room.
  Scenario late = s;
  late.ots.latency_ms = 500;
  CHECK(derive_filter_config(late, spec, setup).eskf.history_capacity >= 100);
  // The bias floor shrinks with the visible time.
  CHECK(bias_floor_deg_s(s, setup, 8.0) < bias_floor_deg_s(s, setup, 2.0));
  CHECK(std::isinf(bias_floor_deg_s(s, setup, 0.0)));
}

TEST_CASE("prepare_variant gives the same calibration truth and readings on 1 and 2 threads", "[bench][runner]") {
  // On two threads the static poses are simulated on their own World beside the tracking truth,
  // and the asked run's readings of them are made there; on one, after the tracking truth.
  const Scenario s = load_scenario(kEstimated).front();
  REQUIRE(s.calibration.source == CalibrationSpec::Source::kEstimated);
  PrepareOptions one;
  one.threads = 1;
  PrepareOptions two;
  two.threads = 2;
  two.calibration_run = 3;
  const VariantSetup a = prepare_variant(s, nullptr, one);
  const VariantSetup b = prepare_variant(s, nullptr, two);
  REQUIRE(a.calibration);
  REQUIRE(b.calibration);
  REQUIRE(a.calibration->poses.size() == 12);
  REQUIRE(b.calibration->poses.size() == a.calibration->poses.size());
  for (std::size_t i = 0; i < a.calibration->poses.size(); ++i) {
    CHECK(same(a.calibration->poses[i].sample, b.calibration->poses[i].sample));
    CHECK(a.calibration->poses[i].settle_steps == b.calibration->poses[i].settle_steps);
  }
  REQUIRE(a.tracking.samples.size() == b.tracking.samples.size());
  CHECK(std::equal(a.tracking.samples.begin(), a.tracking.samples.end(), b.tracking.samples.begin(),
                   [](const TruthSample& x, const TruthSample& y) { return same(x, y); }));
  // Run 3's readings came from the calibration thread: the cache holds them before anyone asks.
  bool made = false;
  const auto cached = b.calibration_readings->get(3, [&] {
    made = true;
    return CalibrationReadings{};
  });
  CHECK_FALSE(made);
  const CalibrationOutcome ca = estimate_calibration(s, a, 3);
  const CalibrationOutcome cb = estimate_calibration(s, b, 3);
  CHECK(same(ca.fusion.q_MI2, cb.fusion.q_MI2));
  CHECK(same(ca.fusion.accel_bias_I2, cb.fusion.accel_bias_I2));
  CHECK(same(ca.fusion.accel_bias_I1, cb.fusion.accel_bias_I1));
  REQUIRE(cached->poses.size() == 12);
  // Another run is made on demand as before.
  CHECK(same(estimate_calibration(s, a, 4).fusion.q_OI1, estimate_calibration(s, b, 4).fusion.q_OI1));
}
