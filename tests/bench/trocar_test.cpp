// The trocar study (bench/studies/trocar.hpp): the constrained filter consistent (tip NEES in its
// band) on simulated MIS runs and far better than double integration, its scenario read strictly,
// and the pivot recording replayed with occlusion windows.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "bench/io/recording_io.hpp"
#include "bench/report/trocar_report.hpp"
#include "bench/scenario/yaml_strict.hpp"
#include "bench/eval/runner.hpp"
#include "bench/studies/trocar.hpp"
#include "sim/sensors/imu_model.hpp"
#include "sim/sensors/rng.hpp"
#include "fusion/filters/chi2.hpp"

using namespace otsimu;
using namespace otsimu::bench;
namespace fs = std::filesystem;

namespace {
const fs::path kScenarios = fs::path(OTSIMU_SOURCE_DIR) / "scenarios" / "mis";
const std::string kPivotFile = std::string(OTSIMU_SHARED_DATA_DIR) + "/pivot-poses/pivot_poses.txt";

double end_rms(const TrocarStudy& st, int m) {
  double s = 0.0;
  for (const TrocarRun& r : st.runs) s += r.methods[m].err_m.back() * r.methods[m].err_m.back();
  return std::sqrt(s / static_cast<double>(st.runs.size()));
}
}  // namespace

TEST_CASE("trocar constrained filter is consistent and beats double integration", "[trocar]") {
  TrocarScenario s = load_trocar_scenario(kScenarios / "trocar_tactical.yaml");
  const int runs = 8;
  const TrocarStudy st = run_trocar(s, runs, 2);
  REQUIRE(st.runs.size() == static_cast<std::size_t>(runs));
  REQUIRE(st.t_s.size() == 500);  // 5 s of IMU2 samples at 100 Hz
  double nees = 0.0, sigma2 = 0.0;
  for (const TrocarRun& r : st.runs) {
    nees += r.methods[0].nees.back() / runs;
    sigma2 += r.methods[0].sigma_m.back() * r.methods[0].sigma_m.back() / runs;
    CHECK(r.port_err_m < 0.5e-3);
  }
  // The mean of 8 chi2(3) draws lies in [chi2(0.005, 24), chi2(0.995, 24)] / 8 = [1.24, 5.70] 99 % of the time.
  CHECK(nees > chi2_quantile(0.005, 3 * runs) / runs);
  CHECK(nees < chi2_quantile(0.995, 3 * runs) / runs);
  const double con = end_rms(st, 0), di = end_rms(st, 1), frozen = end_rms(st, 2);
  CHECK(std::sqrt(sigma2) / con > 0.5);
  CHECK(std::sqrt(sigma2) / con < 2.0);
  CHECK(con < di / 5.0);
  CHECK(con < frozen / 5.0);
  const Json summary = trocar_summary(st, "trocar_tactical.yaml", Json::object());
  CHECK(summary["methods"]["constrained"]["tip_end_rms_mm"].get<double>() == Approx(con * 1e3));
  CHECK(trocar_table(summary).find("constrained") != std::string::npos);
}

TEST_CASE("trocar breathing port followed as a fitted sine is better than as a Gauss-Markov port and consistent",
          "[trocar]") {
  TrocarScenario s = load_trocar_scenario(kScenarios / "trocar_breathing_tactical.yaml");
  const int runs = 8;
  s.filter.port_motion_periodic = false;
  const double gauss_markov = end_rms(run_trocar(s, runs, 2), 0);
  s.filter.port_motion_periodic = true;
  const TrocarStudy st = run_trocar(s, runs, 2);
  const double periodic = end_rms(st, 0);
  INFO("Gauss-Markov port " << gauss_markov * 1e3 << " mm, periodic " << periodic * 1e3 << " mm");
  CHECK(periodic < 0.5 * gauss_markov);
  double nees = 0.0;
  for (const TrocarRun& r : st.runs) nees += r.methods[0].nees.back() / runs;
  CHECK(nees > chi2_quantile(0.005, 3 * runs) / runs);
  CHECK(nees < chi2_quantile(0.995, 3 * runs) / runs);
}

TEST_CASE("trocar hand occluder hides the window by line of sight and the filter holds the tip", "[trocar]") {
  const TrocarScenario s = load_trocar_scenario(kScenarios / "trocar_hand_tactical.yaml");
  REQUIRE(s.occluder == TrocarScenario::Occluder::kHand);
  const int runs = 4;
  const TrocarStudy st = run_trocar(s, runs, 2);
  for (const TrocarRun& r : st.runs) {
    CHECK(r.window_frames == 100);  // 5 s at 20 Hz
    CHECK(r.window_hidden == r.window_frames);
    // The slide in and out (0.3 s each) hides a few frames beside the window, not many.
    CHECK(r.outside_hidden > 0);
    CHECK(r.outside_hidden < 12);
    CHECK(r.port_err_m < 0.5e-3);
  }
  CHECK(end_rms(st, 0) < 1e-3);
  CHECK(end_rms(st, 0) < end_rms(st, 1) / 5.0);
  const Json summary = trocar_summary(st, "trocar_hand_tactical.yaml", Json::object());
  CHECK(summary["occluder"] == "hand");
  CHECK(summary["window_hidden_fraction"].get<double>() == 1.0);
  CHECK(trocar_table(summary).find("line of sight") != std::string::npos);

  // A scheduled window hides exactly the window.
  TrocarScenario sched = s;
  sched.occluder = TrocarScenario::Occluder::kScheduled;
  const TrocarRun r = run_trocar_once(sched, trocar_truth(sched), 0);
  CHECK(r.window_hidden == r.window_frames);
  CHECK(r.outside_hidden == 0);
}

TEST_CASE("trocar clip states follow the constrained filter at every IMU2 sample", "[trocar]") {
  const TrocarScenario s = load_trocar_scenario(kScenarios / "trocar_hand_tactical.yaml");
  const TruthTrajectory truth = trocar_truth(s);
  std::vector<TrocarState> states;
  const TrocarRun r = run_trocar_once(s, truth, 0, &states);
  REQUIRE(states.size() > 1500);  // 15.1 s at 100 Hz
  // The state at the window's end is the one the tip trace ends with.
  const TimeNs t_end = s_to_ns(s.visible_s + s.occluded_s);
  const auto it = std::find_if(states.begin(), states.end(), [&](const TrocarState& x) { return x.t_ns >= t_end; });
  REQUIRE(it != states.end());
  const TrocarState& end = *it;
  CHECK_FALSE(end.visible);
  CHECK(end.port_set);
  const double tip_err = (end.tip_O - truth_on_grid(truth, end.t_ns).p_OT_O).norm();
  CHECK(tip_err < 2e-3);
  CHECK(tip_err == Approx(r.methods[0].err_m.back()).margin(1e-9));
  CHECK(states.front().t_ns < states.back().t_ns);
}

TEST_CASE("trocar gravity direction covariance matches the scatter of simulated IMU1 draws", "[trocar]") {
  // IMU1 as the scenes mount it (sim/sensors/mis_motion.hpp), the project's default accelerometer
  // (1 % scale, 6 mrad misalignment); the sensor model's own turn-on draws.
  const sensors::MisScene scene;
  const sensors::ImuParams imu;
  const Mat3 R_OI1 = scene.q_OI1.toRotationMatrix();
  const Vec3 n_O = scene.rig.gravity_dir_O.normalized(), n_I = R_OI1.transpose() * n_O;
  Mat3 scatter = Mat3::Zero();
  const int draws = 400;
  for (int k = 0; k < draws; ++k) {
    const sensors::ImuModel m(imu, ImuId::I1, Rng::for_stream(5, static_cast<std::uint64_t>(k), "imu1"));
    const Vec3 read_O = R_OI1 * (m.turn_on().accel_matrix() * n_I).normalized();
    const Vec3 e = read_O - read_O.dot(n_O) * n_O;  // the direction's error across gravity (small angles)
    scatter += e * e.transpose() / draws;
  }
  const Mat3 C = gravity_dir_covariance(imu.accel, scene.q_OI1, n_O);
  INFO("predicted " << C << "\nscatter " << scatter);
  CHECK((C * n_O).norm() < 1e-15);
  // The trace of 400 draws' scatter is within 15 % of its expectation (2 sigma: 10 %).
  CHECK(scatter.trace() == Approx(C.trace()).epsilon(0.15));
  CHECK((scatter - C).norm() < 0.25 * C.norm());
  CHECK(std::sqrt(C.trace() / 2.0) > 4e-3);  // about 6 mrad per axis across gravity
}

TEST_CASE("trocar tight gyro beside a consumer accelerometer does not diverge", "[trocar]") {
  // A tactical gyro's scale and misalignment with the default accelerometer: IMU1's misalignment
  // tilts gravity by about 6 mrad, which the tight gyro cannot pass off as orientation. Without
  // gravity states runs 4 and 7 locked out the OTS (every frame gated from about 3.5 s) and ended
  // metres off.
  TrocarScenario s = load_trocar_scenario(kScenarios / "trocar.yaml");
  s.imu.gyro.scale_factor_sigma = Vec3::Constant(1e-4);
  s.imu.gyro.misalignment_sigma_rad = 0.006 * kRadPerDeg;
  const TruthTrajectory truth = trocar_truth(s);
  for (const std::uint64_t run : {4u, 7u}) {
    const TrocarRun r = run_trocar_once(s, truth, run);
    INFO("run " << run);
    CHECK(r.methods[0].err_m.back() < 0.02);
    CHECK(r.methods[0].nees.back() < 20.0);
  }
}

TEST_CASE("trocar scenario is read strictly", "[trocar]") {
  const fs::path dir = fs::temp_directory_path() / "otsimu_trocar_test";
  fs::create_directories(dir);
  const fs::path file = dir / "bad.yaml";
  {
    std::ofstream f(file);
    f << "runs: 3\nscene:\n  pivot_amplitude_deg: 10\n  insertion_mx_mm: 100\n";
  }
  try {
    (void)load_trocar_scenario(file);
    FAIL("an unknown key was accepted");
  } catch (const ConfigError& e) {
    CHECK(e.line() == 4);
    CHECK(std::string(e.what()).find("insertion_mx_mm") != std::string::npos);
  }
  {
    std::ofstream f(file);
    f << "scene:\n  insertion_min_mm: 120\n  insertion_max_mm: 100\n";
  }
  CHECK_THROWS_AS(load_trocar_scenario(file), ConfigError);
  Json effective;
  const TrocarScenario s = load_trocar_scenario(kScenarios / "trocar_breathing.yaml", &effective);
  CHECK(s.scene.breathing_amplitude_mm == 3.0);
  CHECK(s.target_end_rms_mm == 1.5);
  CHECK(effective["imu"]["accelerometer_noise_density"].get<double>() == Approx(2.94e-3).epsilon(1e-3));
  fs::remove_all(dir);
}

TEST_CASE("trocar pivot replay holds the tip near the recording's own residual", "[trocar]") {
  const recording::OtsRecording rec = recording::read_pose_lines(kPivotFile);
  const PivotReplay r = replay_pivot_constraint(rec.samples, 4.0, 2.0, kPivotFile);
  CHECK(r.poses == 1151);
  CHECK(r.windows >= 8);
  CHECK(r.hidden_poses > 300);
  CHECK(r.full_rms_residual_m * 1e3 == Approx(1.838).margin(0.001));
  // Out of sample the tip held at the pivot errs more than the in-sample residual, not by much.
  CHECK(r.hidden_rms_component_m > r.visible_rms_residual_m);
  CHECK(r.hidden_rms_component_m * 1e3 < 3.0);
  CHECK(r.hidden_rms_3d_m == Approx(std::sqrt(3.0) * r.hidden_rms_component_m));
}
