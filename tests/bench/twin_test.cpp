#include "bench/studies/twin.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <fstream>
#include <string>

#include "bench/eval/runner.hpp"
#include "bench/report/twin_report.hpp"
#include "tests/support/temp_dir.hpp"

using otsimu::testing::TempDir;

using namespace otsimu;
using namespace otsimu::bench;

namespace {

// A short stage run without a scheduled window (the replay withholds its own) and with the
// truth calibration; `extra` is appended (e.g. a noisier gyro for the "real" rig).
Scenario scenario(const TempDir& dir, const std::string& name, const std::string& extra) {
  const std::filesystem::path file = dir.path / (name + ".yaml");
  std::ofstream(file) << "name: " << name << "\nseed: 7\nruns: 40\ncalibration: {source: truth}\n"
                      << "motion: {rest_s: 3, type: sine, amplitude_deg: 15, period_s: 4}\n"
                      << "occlusion: {accumulate_s: 14, window_s: 3, schedule_window: false}\n"
                      << "ots: {model: pose, orientation_noise_deg: 0.05, rate_hz: 100}\n"
                      << "filters: [eskf, gyro]\n"
                      << extra;
  return load_scenario(file).front();
}

// One run of `s` (an index the twin's draws never use) as a recording, and the settings a
// replay of it needs: the truth calibration, two windows.
struct Real {
  Recording recording;
  ReplaySettings settings;
};
Real real_rig(const Scenario& s, const Scenario& sensors, std::uint64_t run = 900) {
  PrepareOptions tracking_only;
  tracking_only.with_calibration = false;
  const VariantSetup setup = prepare_variant(s, nullptr, tracking_only);
  PreparedRun pr = prepare_run(s, setup, run);
  Real r;
  r.recording.stream = std::move(pr.sensors.stream);
  r.recording.t0_ns = 0;
  r.settings.rest_s = s.rest_s;
  r.settings.occlude_s = {{8.0, 11.0}, {14.0, 17.0}};
  r.settings.calibration.q_MI2 = setup.tracking.rig.q_MI2;
  r.settings.calibration.q_OI1 = setup.tracking.samples.front().q_OI1;
  r.settings.sensors = sensors;
  r.settings.ots_cov_theta_O = setup.ots_cov_theta_O;
  r.settings.ots_rate_hz = 20.0;
  return r;
}

}  // namespace

TEST_CASE("mean_end_errors averages the windows and skips NaN", "[twin]") {
  ReplayResult r;
  r.variant.scenario.filters.resize(2);
  for (const double e : {0.1, std::nan(""), 0.3}) {
    RunMetrics m;
    m.filters.resize(2);
    m.filters[0].end_error_deg = e;
    m.filters[1].end_error_deg = std::nan("");
    r.variant.mc.runs.push_back(m);
  }
  const std::vector<double> mean = mean_end_errors(r);
  REQUIRE(mean.size() == 2);
  CHECK(mean[0] == Approx(0.2));
  CHECK(std::isnan(mean[1]));
}

TEST_CASE("a twin holds recordings of its own rig in its band and misses a drifting rig", "[twin]") {
  TempDir dir("twin");
  const Scenario model = scenario(dir, "model", "");
  const Real same = real_rig(model, model);
  const ReplayResult real = replay(same.recording, same.settings);
  TwinOptions o;
  o.threads = 2;
  const TwinVariantResult twin = run_twin(model, same.recording, same.settings, real, o);
  REQUIRE(twin.draws == 40);
  REQUIRE(twin.filters.size() == 2);
  for (const TwinFilterComparison& c : twin.filters) {
    CHECK(c.twin_deg.size() == 40);
    CHECK(c.twin_low_deg < c.twin_median_deg);
    CHECK(c.twin_median_deg < c.twin_high_deg);
  }
  // Ten more recordings of the same rig (other noise draws): the 5-95 % band of 40 draws holds a
  // new one with probability about 0.86 (order statistics), so at least 6 of 10 per filter
  // (binomial: fewer by chance about 1 in 120).
  std::vector<int> held(2, 0);
  for (std::uint64_t k = 0; k < 10; ++k) {
    const Real r = real_rig(model, model, 901 + k);
    const std::vector<double> e = mean_end_errors(replay(r.recording, r.settings));
    for (std::size_t f = 0; f < 2; ++f)
      held[f] += e[f] >= twin.filters[f].twin_low_deg && e[f] <= twin.filters[f].twin_high_deg ? 1 : 0;
  }
  CHECK(held[0] >= 6);
  CHECK(held[1] >= 6);
  REQUIRE(twin.ratios.size() == 1);
  CHECK(twin.ratios[0].numerator == "eskf");
  CHECK(std::isfinite(twin.ratios[0].twin_median));

  // The same motion on a rig whose gyro bias jumps by 0.3 deg/s after the rest (a source the
  // twin lacks): the twin predicts far too small an error for the gyro-only filter.
  const Scenario drifting = scenario(dir, "drifting", "imu: {gyro: {bias_step_deg_s: [0.3, -0.3, 0.3], bias_step_time_s: 4}}\n");
  const Real other = real_rig(drifting, model);
  const ReplayResult real_drifting = replay(other.recording, other.settings);
  const TwinVariantResult miss = run_twin(model, other.recording, other.settings, real_drifting, o);
  const TwinFilterComparison& gyro = miss.filters[1];
  INFO("gyro: real " << gyro.real_deg << ", twin " << gyro.twin_low_deg << " .. " << gyro.twin_high_deg);
  CHECK(gyro.filter == "gyro");
  CHECK(gyro.real_deg > gyro.twin_high_deg);
  CHECK_FALSE(twin_table({twin, miss}).empty());
}
