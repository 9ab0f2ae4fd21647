// motion.type: recorded (scenarios/README.md, "Recorded motion"): the keys and their errors, the
// bench's setup and runs on a recorded motion, and the simulated gyro along a real BROAD trial's
// optical trajectory against that trial's own gyro.
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include "bench/eval/runner.hpp"
#include "bench/io/hdf5_recording.hpp"
#include "bench/scenario/recorded_source.hpp"
#include "bench/scenario/scenario.hpp"
#include "bench/scenario/yaml_strict.hpp"
#include "fusion/so3.hpp"
#include "sim/sensors/analytic_trajectory.hpp"
#include "sim/sensors/stream.hpp"
#include "tests/support/temp_dir.hpp"

using namespace otsimu;
using namespace otsimu::bench;
using Catch::Matchers::Contains;
namespace fs = std::filesystem;

namespace {

const fs::path kBroad03 = fs::path(OTSIMU_SHARED_DATA_DIR) / "broad" / "03_undisturbed_slow_rotation_C.hdf5";

fs::path write(const fs::path& file, const std::string& text) {
  fs::create_directories(file.parent_path());
  std::ofstream(file) << text;
  return file;
}

ConfigError error_of(const fs::path& file) {
  try {
    load_scenario(file);
  } catch (const ConfigError& e) {
    return e;
  }
  FAIL("no ConfigError for " << file);
  throw std::logic_error("unreachable");
}

// A turn about a tilted vertical-ish axis in O = W (gravity -z_O), its truth.csv over `seconds`.
sensors::AxisRotationScene scene() {
  sensors::AxisRotationScene sc;
  sc.rig.stage_axis_O = Vec3(0.2, 0.1, 1.0).normalized();
  sc.rig.gravity_dir_O = -Vec3::UnitZ();
  sc.rig.q_MI2 = Quat::Identity();
  sc.p_MI2_M = Vec3::Zero();
  sc.p_OA_O = Vec3(0.05, 0.0, 1.0);
  return sc;
}
fs::path write_truth_csv(const fs::path& dir, double seconds) {
  const TruthTrajectory tr = sensors::make_axis_rotation(scene(), sensors::sine_profile(0.6, 3.0), seconds);
  fs::create_directories(dir);
  sensors::write_truth_csv(dir / "truth.csv", tr.samples);
  return dir / "truth.csv";
}

std::string recorded_yaml(const std::string& motion_keys, const std::string& more = "") {
  return "name: rec\nruns: 2\nmotion: {type: recorded, rest_s: 1, " + motion_keys +
         "}\nimu: {rate_hz: 200}\nots: {rate_hz: 50, model: pose, enforce_volume: false}\n"
         "occlusion: {accumulate_s: 3, window_s: 2}\ncalibration: {source: truth}\nfilters: [eskf, gyro]\n" + more;
}

}  // namespace

TEST_CASE("A recorded motion from truth.csv: span, truth and runs", "[bench][recorded]") {
  otsimu::testing::TempDir dir("recorded");
  write_truth_csv(dir.path / "rec", 8.0);
  const auto v = load_scenario(write(dir.path / "s.yaml", recorded_yaml("file: rec/truth.csv, format: otsimu")));
  REQUIRE(v.size() == 1);
  const Scenario& s = v.front();
  CHECK(s.motion.type == MotionSpec::Type::kRecorded);
  CHECK(s.duration_s() == Approx(8.0));
  CHECK(s.motion.recorded_origin_ns == 0);
  CHECK(s.motion.recorded_path == dir.path / "rec/truth.csv");
  CHECK(s.effective.at("motion").at("knot_s") == 0.025);
  const VariantSetup setup = prepare_variant(s);
  CHECK(setup.tracking.dt_ns == 1'000'000);  // divides the 5 ms IMU period
  REQUIRE(setup.tracking.samples.size() == 8001);
  double max_w = 0, max_f = 0;
  for (const TruthSample& t : setup.tracking.samples) {
    if (t.t_ns < s_to_ns(0.5) || t.t_ns > s_to_ns(7.5)) continue;
    const sensors::AxisMotion m = sensors::sine_profile(0.6, 3.0)(ns_to_s(t.t_ns));
    const TruthSample x = sensors::axis_rotation_sample(scene(), m, t.t_ns);
    max_w = std::max(max_w, (t.omega_I2_I2 - x.omega_I2_I2).norm());
    max_f = std::max(max_f, (t.f_I2_I2 - x.f_I2_I2).norm());
  }
  CHECK(max_w < 1e-3);  // rad/s, after the spline's smoothing of a noiseless input
  CHECK(max_f < 1e-2);  // m/s^2
  const RunMetrics rm = run_once(s, setup, 0, nullptr);
  REQUIRE(rm.filters.size() == 2);
  CHECK(std::isfinite(rm.filters[0].divergence_rate_deg_s));
}

TEST_CASE("A recorded motion's from_s and to_s cut the recording and move t = 0", "[bench][recorded]") {
  otsimu::testing::TempDir dir("recorded");
  write_truth_csv(dir.path / "rec", 10.0);
  const auto v = load_scenario(
      write(dir.path / "s.yaml", recorded_yaml("file: rec/truth.csv, from_s: 2, to_s: 9, knot_s: 0.1")));
  const Scenario& s = v.front();
  CHECK(s.duration_s() == Approx(7.0));
  CHECK(s.motion.recorded_origin_ns == s_to_ns(2.0));
  const VariantSetup setup = prepare_variant(s);
  const TruthSample x = sensors::axis_rotation_sample(scene(), sensors::sine_profile(0.6, 3.0)(3.0), s_to_ns(3.0));
  CHECK(so3::angle_between(truth_on_grid(setup.tracking, s_to_ns(1.0)).q_OM, x.q_OM) < 1e-5);
}

TEST_CASE("The testbed's own truth.csv replayed with frame: placement gives the stage's motion", "[bench][recorded]") {
  otsimu::testing::TempDir dir("recorded");
  const auto stage = load_scenario(write(dir.path / "stage.yaml",
                                         "name: stage\nruns: 1\nmotion: {rest_s: 1, type: sine, amplitude_deg: 10, "
                                         "period_s: 5}\nocclusion: {accumulate_s: 4, window_s: 2}\n"
                                         "calibration: {source: truth}\n"));
  const VariantSetup a = prepare_variant(stage.front());
  sensors::write_truth_csv(dir.path / "truth.csv", a.tracking.samples);
  const auto replayed = load_scenario(write(dir.path / "rec.yaml", recorded_yaml("file: truth.csv, frame: placement")));
  const VariantSetup b = prepare_variant(replayed.front());
  // The OTS stands where the stage scenario put it: gravity has the same direction in O.
  CHECK((b.tracking.rig.gravity_dir_O - a.tracking.rig.gravity_dir_O).norm() < 1e-9);
  double max_w = 0;
  for (TimeNs t = s_to_ns(2.0); t <= s_to_ns(6.5); t += 5'000'000) {
    const TruthSample& x = truth_on_grid(a.tracking, t);
    const TruthSample& y = truth_on_grid(b.tracking, t);
    max_w = std::max(max_w, (a.tracking.rig.q_MI2 * x.omega_I2_I2 - y.omega_I2_I2).norm());  // both in M
  }
  CHECK(max_w < 1e-3);  // rad/s, of 0.22
  // At rest both IMU2s read g0 up, in M.
  const TruthSample& x = truth_on_grid(a.tracking, s_to_ns(0.5));
  const TruthSample& y = truth_on_grid(b.tracking, s_to_ns(0.5));
  CHECK((a.tracking.rig.q_MI2 * x.f_I2_I2 - y.f_I2_I2).norm() < 1e-6);
}

TEST_CASE("Recorded motion errors name the file position and the key", "[bench][recorded]") {
  otsimu::testing::TempDir dir("recorded");
  write_truth_csv(dir.path / "rec", 8.0);
  SECTION("missing file") {
    const ConfigError e = error_of(write(dir.path / "a.yaml", recorded_yaml("hdf5: nowhere.hdf5")));
    CHECK(e.key_path() == "motion.hdf5");
    CHECK(e.line() == 3);
    CHECK_THAT(e.message(), Contains("no such file") && Contains("nowhere.hdf5"));
  }
  SECTION("too few frames") {
    std::ifstream in(dir.path / "rec/truth.csv");
    std::string text, line;
    for (int i = 0; i < 4 && std::getline(in, line); ++i) text += line + "\n";  // header + 3 rows
    write(dir.path / "few/truth.csv", text);
    const ConfigError e = error_of(write(dir.path / "b.yaml", recorded_yaml("file: few/truth.csv")));
    CHECK(e.key_path() == "motion.file");
    CHECK_THAT(e.message(), Contains("at least 4 are needed"));
  }
  SECTION("not an otsimu file") {
    write(dir.path / "x.csv", "a,b\n1,2\n");
    const ConfigError e = error_of(write(dir.path / "c.yaml", recorded_yaml("file: x.csv")));
    CHECK(e.key_path() == "motion.file");
    CHECK_THAT(e.message(), Contains("not an otsimu truth.csv or ots.csv"));
  }
  SECTION("the timeline outside the span, unless the window is not scheduled") {
    const std::string keys = "file: rec/truth.csv";
    const std::string late = "occlusion: {accumulate_s: 5, window_s: 4}\n";
    std::string text = recorded_yaml(keys);
    text.replace(text.find("occlusion:"), text.find("calibration:") - text.find("occlusion:"), late);
    const ConfigError e = error_of(write(dir.path / "d.yaml", text));
    CHECK(e.key_path() == "occlusion.window_s");
    CHECK_THAT(e.message(), Contains("beyond the recorded motion's span") && Contains("schedule_window: false"));
    text.replace(text.find(late), late.size(), "occlusion: {accumulate_s: 5, window_s: 4, schedule_window: false}\n");
    CHECK(load_scenario(write(dir.path / "d2.yaml", text)).front().duration_s() == Approx(8.0));
  }
  SECTION("a window past the span") {
    std::string text = recorded_yaml("file: rec/truth.csv");
    text.replace(text.find("window_s: 2}"), 12, "window_s: 2, windows: [{start_s: 7, end_s: 8.5}]}");
    const ConfigError e = error_of(write(dir.path / "e.yaml", text));
    CHECK(e.key_path() == "occlusion.windows[0].end_s");
    CHECK_THAT(e.message(), Contains("recorded motion's span"));
  }
  SECTION("rest past the span") {
    std::string text = recorded_yaml("file: rec/truth.csv");
    text.replace(text.find("rest_s: 1"), 9, "rest_s: 9");
    CHECK(error_of(write(dir.path / "f.yaml", text)).key_path() == "motion.rest_s");
  }
  SECTION("an estimated calibration") {
    std::string text = recorded_yaml("file: rec/truth.csv");
    text.replace(text.find("calibration: {source: truth}"), 28, "calibration: {source: estimated}");
    const ConfigError e = error_of(write(dir.path / "g.yaml", text));
    CHECK(e.key_path() == "calibration.source");
    CHECK_THAT(e.message(), Contains("source: truth"));
  }
  SECTION("IMUs of unrelated rates") {
    const ConfigError e =
        error_of(write(dir.path / "h.yaml", recorded_yaml("file: rec/truth.csv", "imu1: {rate_hz: 285.714}\n")));
    CHECK(e.key_path() == "imu1");
    CHECK_THAT(e.message(), Contains("same rate_hz"));
  }
  SECTION("both or neither source") {
    CHECK(error_of(write(dir.path / "i.yaml", recorded_yaml("file: rec/truth.csv, hdf5: x.hdf5"))).key_path() ==
          "motion.file");
    CHECK(error_of(write(dir.path / "j.yaml", recorded_yaml("knot_s: 0.05"))).key_path() == "motion.type");
  }
  SECTION("stage keys are not recorded keys") {
    CHECK(error_of(write(dir.path / "k.yaml", recorded_yaml("file: rec/truth.csv, amplitude_deg: 3"))).key_path() ==
          "motion.amplitude_deg");
  }
}

TEST_CASE("BROAD 03: the ideal gyro along the optical trajectory follows the trial's gyro", "[bench][recorded]") {
  // The trial's optical poses as a recorded motion (the default knots), and its real gyro.
  MotionSpec m;
  m.type = MotionSpec::Type::kRecorded;
  m.hdf5 = kBroad03.string();
  load_recorded_motion(m, kBroad03);
  const recording::Hdf5Recording rec = recording::read_hdf5_recording(kBroad03);
  CHECK(m.recorded_span_s > 200.0);
  const auto moving = [](TimeNs t) { return t >= s_to_ns(50.0) && t <= s_to_ns(160.0); };  // movement: 45.7-166 s
  // RMS of (real - simulated) over the movement, the gyro's stamps taken `offset_ns` late (it
  // lags the optical stream by ~2.4 ms: replay's motion calibration finds +2.39 +- 0.25 ms).
  const auto rms = [&](TimeNs offset_ns) {
    double sq = 0, ref = 0;
    std::size_t n = 0;
    for (const ImuSample& x : rec.imu) {
      if (!moving(x.t_ns)) continue;
      const Vec3 w = m.recorded->evaluate(m.recorded_origin_ns + x.t_ns - offset_ns).omega_M;  // M = I2
      sq += (x.gyro_rad_s - w).squaredNorm();
      ref += w.squaredNorm();
      ++n;
    }
    return std::make_pair(std::sqrt(sq / static_cast<double>(n)), std::sqrt(ref / static_cast<double>(n)));
  };
  // The same from the raw frames: central differences of neighbouring optical frames.
  double sq_fd = 0;
  std::size_t n_fd = 0;
  for (std::size_t i = 1; i + 1 < rec.ots.size(); ++i) {
    const OtsSample &a = rec.ots[i - 1], &b = rec.ots[i + 1];
    const auto row = static_cast<std::size_t>(std::llround(ns_to_s(rec.ots[i].t_ns) * rec.rate_hz));
    if (!moving(rec.ots[i].t_ns) || b.t_ns - a.t_ns > 8'000'000 || row >= rec.imu.size()) continue;
    const Vec3 w = so3::log(a.q_OM.conjugate() * b.q_OM) / ns_to_s(b.t_ns - a.t_ns);
    sq_fd += (rec.imu[row].gyro_rad_s - w).squaredNorm();
    ++n_fd;
  }
  const double finite_difference = std::sqrt(sq_fd / static_cast<double>(n_fd));
  const auto [at_offset, motion_rms] = rms(2'400'000);
  const auto [at_zero, unused] = rms(0);
  INFO("RMS gyro difference " << at_offset * kDegPerRad << " deg/s at 2.4 ms, " << at_zero * kDegPerRad
                              << " deg/s at 0, raw frames " << finite_difference * kDegPerRad << " deg/s; RMS rate "
                              << motion_rms * kDegPerRad << " deg/s");
  CHECK(motion_rms * kDegPerRad > 100.0);  // a real motion, not the rest
  // The time offset is real, and the spline is a better rate than the raw frames give.
  CHECK(at_offset < at_zero);
  CHECK(at_offset < 0.75 * finite_difference);
  // Measured: 5.8 of 128 deg/s (4.5 %; most of it about x_I2, the hand's quick turns).
  CHECK(at_offset < 0.06 * motion_rms);

  // The accelerometer: f = R_OM^T (a_O - g_O) with g_O = -g0 z_O (ENU) against the trial's own,
  // and against gravity alone (what the stage's slow motion would give). Measured: 0.70 m/s^2
  // against 1.24 m/s^2, and a mean difference of 0.05 m/s^2 (the frame and sign of gravity).
  double sq_f = 0, sq_g = 0;
  Vec3 mean = Vec3::Zero();
  std::size_t n_f = 0;
  for (const ImuSample& x : rec.imu) {
    if (!moving(x.t_ns)) continue;
    const sim::MotionState ms = m.recorded->evaluate(m.recorded_origin_ns + x.t_ns - 2'400'000);
    const Vec3 up(0, 0, kStandardGravity);
    const Vec3 d = x.accel_m_s2 - ms.q_OM.conjugate() * (ms.a_O + up);
    sq_f += d.squaredNorm();
    mean += d;
    sq_g += (x.accel_m_s2 - ms.q_OM.conjugate() * up).squaredNorm();
    ++n_f;
  }
  mean /= static_cast<double>(n_f);
  INFO("accelerometer RMS difference " << std::sqrt(sq_f / static_cast<double>(n_f)) << " m/s^2, gravity alone "
                                       << std::sqrt(sq_g / static_cast<double>(n_f)) << " m/s^2, mean " << mean.transpose());
  CHECK(sq_f < 0.36 * sq_g);  // the RMS at most 0.6 of gravity alone's
  CHECK(mean.norm() < 0.15);
}

TEST_CASE("prepare_variant refuses to stream a recorded motion's truth and releases the waiting reader", "[bench][recorded]") {
  otsimu::testing::TempDir dir("recorded");
  write_truth_csv(dir.path / "rec", 8.0);
  const Scenario s = load_scenario(write(dir.path / "s.yaml", recorded_yaml("file: rec/truth.csv, format: otsimu"))).front();
  TruthProgress progress;
  TruthProgress::Seen seen{1, false, false};
  std::thread reader([&] { seen = TruthProgress::Reading(progress).wait_beyond(0); });
  PrepareOptions o;
  o.truth_progress = &progress;
  CHECK_THROWS_WITH(prepare_variant(s, nullptr, o), Catch::Matchers::Contains("not for a recorded motion"));
  reader.join();  // would hang if nothing told the reader
  CHECK(seen.abandoned);
  CHECK(seen.count == 0);
}
