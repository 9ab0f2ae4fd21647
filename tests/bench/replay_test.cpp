#include "bench/studies/replay.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "bench/eval/runner.hpp"
#include "bench/scenario/yaml_strict.hpp"
#include "sim/sensors/stream.hpp"
#include "tests/support/temp_dir.hpp"

using otsimu::testing::TempDir;

using namespace otsimu;
using namespace otsimu::bench;

namespace {

const std::filesystem::path kScenario = std::filesystem::path(OTSIMU_SOURCE_DIR) / "tests/cli/data/replay_short.yaml";

// The bench's run 0 of the test scenario, and that run's files as `otsimu simulate` writes them.
struct Simulated {
  Scenario scenario;
  VariantSetup setup;
  sensors::SensorRun run;
  RunMetrics bench;
};

const Simulated& simulated() {
  static const Simulated sim = [] {
    Simulated s;
    s.scenario = load_scenario(kScenario).front();
    PrepareOptions tracking_only;
    tracking_only.with_calibration = false;
    s.setup = prepare_variant(s.scenario, nullptr, tracking_only);
    s.run = sensors::simulate_sensors(s.setup.tracking, s.setup.tracking_sensors, s.scenario.seed, 0);
    s.bench = run_once(s.scenario, s.setup, 0, nullptr);
    return s;
  }();
  return sim;
}

void write_files(const Simulated& s, const std::filesystem::path& dir) {
  // Exactly what cmd_simulate.cpp writes.
  sensors::write_imu_csv(dir / "imu.csv", s.run.stream.imu);
  sensors::write_ots_csv(dir / "ots.csv", s.run.stream.ots, s.run.stream.ots_reason);
  sensors::write_truth_csv(dir / "truth.csv", s.setup.tracking.samples);
}

// The settings that make a replay of run 0 the bench's run 0: the truth calibration as the
// bench takes it (calibration.source: truth), the scenario's sensors and filters, its window.
ReplaySettings bench_settings(const Simulated& s) {
  ReplaySettings set;
  const Scenario& sc = s.scenario;
  set.rest_s = sc.rest_s;
  set.occlude_s = {{sc.occlusion_start_s(), sc.occlusion_end_s()}};
  set.calibration.q_MI2 = s.setup.tracking.rig.q_MI2;
  set.calibration.q_OI1 = s.setup.tracking.samples.front().q_OI1;
  set.calibration.accel_bias_I1 = s.run.imu1_turn_on.accel_bias;
  set.calibration.accel_bias_I2 = s.run.imu2_turn_on.accel_bias;
  set.calibration.p_MT_M = s.setup.tracking.rig.p_MT_M;
  set.sensors = sc;
  set.ots_cov_theta_O = s.setup.ots_cov_theta_O;
  set.tip_dir_M = s.setup.tracking.rig.p_MT_M;
  set.instrument_length_m = sc.instrument_length_mm * 1e-3;
  return set;
}

std::vector<std::string> read_lines(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::vector<std::string> out;
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}
void write_lines(const std::filesystem::path& p, const std::vector<std::string>& lines) {
  std::ofstream out(p);
  for (const auto& l : lines) out << l << "\n";
}
// Field k (0-based) of a CSV line replaced.
std::string with_field(const std::string& line, std::size_t k, const std::string& value) {
  std::vector<std::string> f;
  std::stringstream ss(line);
  for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
  f.at(k) = value;
  std::string out;
  for (std::size_t i = 0; i < f.size(); ++i) out += (i ? "," : "") + f[i];
  return out;
}

}  // namespace

TEST_CASE("replay of a simulated recording gives the bench's figures for that run", "[replay]") {
  const Simulated& s = simulated();
  TempDir dir("bench");
  write_files(s, dir.path);
  RecordingFiles files;
  files.imu = dir.path / "imu.csv";
  files.ots = dir.path / "ots.csv";
  files.truth = dir.path / "truth.csv";
  const Recording rec = read_recording(files);
  REQUIRE(rec.t0_ns == 0);
  REQUIRE(rec.stream.imu.size() == s.run.stream.imu.size());
  REQUIRE(rec.stream.ots.size() == s.run.stream.ots.size());
  for (const auto& r : rec.reports) CHECK(r.skipped_rows() == 0);

  const ReplayResult r = replay(rec, bench_settings(s));
  REQUIRE(r.variant.mc.runs.size() == 1);
  const RunMetrics& got = r.variant.mc.runs.front();
  REQUIRE(got.filters.size() == s.bench.filters.size());
  // The window is already hidden in ots.csv (the scenario schedules it): nothing more to withhold.
  CHECK(r.ots_withheld == 0);
  CHECK(got.rms_visible_raw_deg == Approx(s.bench.rms_visible_raw_deg).epsilon(0).margin(1e-9));
  for (std::size_t fi = 0; fi < got.filters.size(); ++fi) {
    INFO("filter " << s.scenario.filters[fi].name);
    const FilterRunMetrics& a = got.filters[fi];
    const FilterRunMetrics& b = s.bench.filters[fi];
    // imu.csv and ots.csv round-trip exactly; truth.csv carries 12 decimals, a few 1e-12 rad
    // (1e-10 deg; 1e-9 mm at the 300 mm tip) per sample: the margins below are 10x that.
    CHECK(a.divergence_rate_deg_s == Approx(b.divergence_rate_deg_s).epsilon(0).margin(1e-9));
    CHECK(a.end_error_deg == Approx(b.end_error_deg).epsilon(0).margin(1e-9));
    CHECK(a.end_rate_deg_s == Approx(b.end_rate_deg_s).epsilon(0).margin(1e-9));
    CHECK(a.tip_error_mm == Approx(b.tip_error_mm).epsilon(0).margin(1e-8));
    CHECK(a.rms_visible_deg == Approx(b.rms_visible_deg).epsilon(0).margin(1e-9));
    CHECK(a.predicted_rate_deg_s == Approx(b.predicted_rate_deg_s).epsilon(1e-9));
    CHECK(a.nees_theta_end == Approx(b.nees_theta_end).epsilon(1e-6));
    CHECK(a.nis_count == b.nis_count);
    CHECK(a.ots_used_in_window == 0);
    CHECK(a.diagnostics.ots_accepted == b.diagnostics.ots_accepted);
  }
  // And the report is the bench's: one variant, every filter with its statistics.
  const Json j = tracking_variant_json(r.variant);
  CHECK(j.at("runs").get<double>() == 1);
  CHECK(j.at("filters").at("eskf").at("divergence_rate_deg_s").at("mean").get<double>() ==
        Approx(s.bench.filters[1].divergence_rate_deg_s).epsilon(0).margin(1e-9));
}

TEST_CASE("replay without a truth scores against the withheld OTS frames", "[replay]") {
  const Simulated& s = simulated();
  TempDir dir("ots_ref");
  write_files(s, dir.path);
  RecordingFiles files;
  files.imu = dir.path / "imu.csv";
  files.ots = dir.path / "ots.csv";
  const Recording rec = read_recording(files);
  REQUIRE_FALSE(rec.truth);
  ReplaySettings set = bench_settings(s);
  // A window of its own while the marker is visible in the recording: 2 s at 20 Hz = 40 frames.
  set.occlude_s = {{4.0, 6.0}, {s.scenario.occlusion_start_s(), s.scenario.occlusion_end_s()}};
  const ReplayResult r = replay(rec, set);
  CHECK(r.ots_withheld == 40);
  CHECK(r.reference == "withheld OTS frames");
  REQUIRE(r.variant.mc.runs.size() == 2);
  // Window 1 (4..6 s) has OTS frames to compare with: 2 s of IMU2 at 100 Hz, both ends.
  CHECK(r.reference_points[0] == 201);
  // Window 2 is the recording's own occlusion: no frame inside [8, 12) s, only the one at its
  // end instant, so one reference point and no rate.
  CHECK(r.reference_points[1] == 1);
  for (const FilterRunMetrics& m : r.variant.mc.runs[0].filters) {
    CHECK(std::isfinite(m.divergence_rate_deg_s));
    CHECK(m.ots_used_in_window == 0);
  }
  for (const FilterRunMetrics& m : r.variant.mc.runs[1].filters) {
    CHECK(std::isnan(m.divergence_rate_deg_s));
    // A recording has no true bias: its NEES is NaN, not a 0 that would read as consistent.
    CHECK(std::isnan(m.nees_bias_start));
  }
  // Against the OTS the gyro baseline's drift (0.03 deg/s per axis since the rest) still shows.
  const std::size_t gyro = 2;
  CHECK(s.scenario.filters[gyro].name == "gyro");
  CHECK(std::abs(r.variant.mc.runs[0].filters[gyro].end_error_deg) > 0.05);
}

TEST_CASE("replay counts each kind of bad row and rejects a file they dominate", "[replay]") {
  const Simulated& s = simulated();
  TempDir dir("bad");
  write_files(s, dir.path);
  // ots.csv columns: t_ns,arrival_ns,visible,spheres_seen,qw,qx,qy,qz,px,py,pz,reason; line 1 is
  // the header, frames are visible until the window at 8 s (line 162).
  auto ots = read_lines(dir.path / "ots.csv");
  ots[9] = with_field(ots[9], 4, "nan");                         // line 10: NaN
  ots[19] = with_field(ots[19], 4, "1.2");                       // line 20: |q| = 1.2
  const auto stamp = [&](std::size_t i) { return ots[i].substr(0, ots[i].find(',')); };
  ots[29] = with_field(ots[29], 0, stamp(27));  // line 30: the time of line 28, backwards
  ots[39] = with_field(ots[39], 0, stamp(38));  // line 40: the time of line 39 again
  ots[49] = "1,2,3";                                             // line 50: wrong column count
  write_lines(dir.path / "ots.csv", ots);
  auto imu = read_lines(dir.path / "imu.csv");
  imu[100] = with_field(imu[100], 3, "inf");  // line 101: an infinite gyro value
  write_lines(dir.path / "imu.csv", imu);

  RecordingFiles files;
  files.imu = dir.path / "imu.csv";
  files.ots = dir.path / "ots.csv";
  files.truth = dir.path / "truth.csv";
  const Recording rec = read_recording(files);
  using recording::RowIssue;
  const recording::ReadReport* ots_report = nullptr;
  std::size_t imu_bad = 0;
  for (const auto& r : rec.reports) {
    if (r.source.find("ots.csv") != std::string::npos) ots_report = &r;
    else imu_bad += r.issue(RowIssue::non_finite).count;
  }
  REQUIRE(ots_report);
  CHECK(ots_report->issue(RowIssue::non_finite).count == 1);
  CHECK(ots_report->issue(RowIssue::non_finite).first_lines == std::vector<std::size_t>{10});
  CHECK(ots_report->issue(RowIssue::non_unit_rotation).first_lines == std::vector<std::size_t>{20});
  CHECK(ots_report->issue(RowIssue::time_backwards).first_lines == std::vector<std::size_t>{30});
  CHECK(ots_report->issue(RowIssue::duplicate_timestamp).first_lines == std::vector<std::size_t>{40});
  CHECK(ots_report->issue(RowIssue::wrong_column_count).first_lines == std::vector<std::size_t>{50});
  CHECK(ots_report->skipped_rows() == 5);
  CHECK(imu_bad == 1);
  CHECK(rec.stream.ots.size() == s.run.stream.ots.size() - 5);
  // The replay still runs on what is left, and summary.json carries the counts.
  const ReplayResult r = replay(rec, bench_settings(s));
  ReplayCalibration cal;
  const Json j = replay_inputs_json(rec, r, cal);
  bool found = false;
  for (const Json& in : j.at("inputs"))
    if (in.at("file").get<std::string>().find("ots.csv") != std::string::npos) {
      CHECK(in.at("skipped_rows").get<double>() == 5);
      CHECK(in.at("skipped").at("time_backwards").at("count").get<double>() == 1);
      found = true;
    }
  CHECK(found);

  // More than half the rows bad: the file is rejected, naming the first bad lines.
  auto worse = read_lines(dir.path / "ots.csv");
  // Lines 2, 4, 6, ... and 3, 7, 11, ...: three rows in four have a timestamp that is no number.
  for (std::size_t i = 1; i < worse.size(); i += 2) worse[i] = with_field(worse[i], 0, "x");
  for (std::size_t i = 2; i < worse.size(); i += 4) worse[i] = with_field(worse[i], 0, "x");
  write_lines(dir.path / "ots.csv", worse);
  try {
    (void)read_recording(files);
    FAIL("a file of mostly bad rows was accepted");
  } catch (const recording::RecordingError& e) {
    const std::string what = e.what();
    CHECK(what.find("ots.csv: rejected") != std::string::npos);
    CHECK(what.find("lines 2, 3, 4") != std::string::npos);
  }
}

TEST_CASE("replay calibration files: own keys, calibrate's JSON, and errors with positions", "[replay]") {
  TempDir dir("cal");
  {
    std::ofstream(dir.path / "cal.yaml") << "rest_s: 3\n"
                                            "q_MI2_wxyz: [0, 1, 0, 0]\n"
                                            "tip_offset_mm: [-14.476, 395.143, -7.558]\n";
  }
  const ReplayCalibration c = load_replay_calibration(dir.path / "cal.yaml");
  CHECK(c.rest_s == Approx(3));
  CHECK(c.fusion.q_MI2.x() == Approx(1));
  CHECK(c.tip_given);
  CHECK(c.fusion.p_MT_M.y() == Approx(0.395143));
  CHECK(std::find(c.defaulted.begin(), c.defaulted.end(), "q_OI1_wxyz") != c.defaulted.end());
  {
    std::ofstream(dir.path / "calibration.json")
        << "{\"label\": \"x\", \"table2\": {\"imu1\": 1},\n"
           " \"estimate\": {\"q_MI2_wxyz\": [1, 0, 0, 0], \"q_OI1_wxyz\": [0, 0, 1, 0],\n"
           "  \"accel_bias_I1_m_s2\": [0.1, 0.2, 0.3], \"accel_bias_I2_m_s2\": [0, 0, 0.5],\n"
           "  \"q_MI2_error_deg\": 0.4}}\n";
  }
  const ReplayCalibration j = load_replay_calibration(dir.path / "calibration.json");
  CHECK(j.fusion.q_OI1.y() == Approx(1));
  CHECK(j.fusion.accel_bias_I1.z() == Approx(0.3));
  CHECK(j.defaulted.empty());
  {
    std::ofstream(dir.path / "bad.yaml") << "rest_s: 3\nq_MI2_wxyz: [2, 0, 0, 0]\n";
  }
  CHECK_THROWS_WITH(load_replay_calibration(dir.path / "bad.yaml"),
                    Catch::Contains("bad.yaml:2:") && Catch::Contains("q_MI2_wxyz") && Catch::Contains("unit quaternion"));
  {
    std::ofstream(dir.path / "typo.yaml") << "rest: 3\n";
  }
  CHECK_THROWS_WITH(load_replay_calibration(dir.path / "typo.yaml"), Catch::Contains("typo.yaml:1:1"));
}

TEST_CASE("replay rejects windows outside the tracked part", "[replay]") {
  const Simulated& s = simulated();
  TempDir dir("windows");
  write_files(s, dir.path);
  RecordingFiles files;
  files.imu = dir.path / "imu.csv";
  files.ots = dir.path / "ots.csv";
  const Recording rec = read_recording(files);
  ReplaySettings set = bench_settings(s);
  set.occlude_s = {{1.0, 3.0}};  // starts inside the 2 s rest
  CHECK_THROWS_WITH(replay(rec, set), Catch::Contains("before the end of the start-up rest"));
  set.occlude_s = {{5.0, 50.0}};
  CHECK_THROWS_WITH(replay(rec, set), Catch::Contains("ends after the recording"));
  set.occlude_s = {{5.0, 7.0}, {6.0, 8.0}};  // overlapping
  CHECK_THROWS_WITH(replay(rec, set), Catch::Contains("starts before the previous one ends"));
  set.occlude_s = {{6.0, 7.0}, {3.0, 4.0}};  // out of order
  CHECK_THROWS_WITH(replay(rec, set), Catch::Contains("starts before the previous one ends"));
}

TEST_CASE("orientation series interpolation: exact at samples, slerp between, gaps refused", "[replay]") {
  OrientationSeries s;
  s.t_ns = {0, 100, 300};
  s.q_OM = {Quat::Identity(), Quat(Eigen::AngleAxisd(0.2, Vec3::UnitZ())), Quat(Eigen::AngleAxisd(0.4, Vec3::UnitZ()))};
  s.max_gap_ns = 150;
  Quat q;
  REQUIRE(s.at(100, q));
  CHECK(q.angularDistance(s.q_OM[1]) == 0.0);
  REQUIRE(s.at(25, q));
  CHECK(q.angularDistance(Quat::Identity()) == Approx(0.05));
  CHECK_FALSE(s.at(200, q));  // 200 ns gap > 150
  CHECK_FALSE(s.at(-1, q));
  CHECK_FALSE(s.at(301, q));
}
