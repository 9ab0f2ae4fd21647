// `otsimu characterise` on simulated recordings of known parameters (bench/studies/characterise.hpp):
// the simulator's own sensor models (sim/sensors: imu_model, ots_model, stream) on an analytic
// 3-axis motion (three incommensurate sines per axis after a still start, as
// tests/fusion/calibration/motion_calibration_test.cpp's rig), no MuJoCo. Issue 13's targets: noise
// densities within 10 %, time offset within 1 ms, mounting within 0.1 deg, the OTS noise's growth
// with speed within 20 %; and the fragment loads as a scenario's include.
#include <catch2/catch.hpp>

#include <cmath>

#include "bench/report/characterise_report.hpp"
#include "bench/studies/characterise.hpp"
#include "fusion/so3.hpp"
#include "sim/sensors/analytic_trajectory.hpp"
#include "sim/sensors/stream.hpp"
#include "tests/support/temp_dir.hpp"

using namespace otsimu;
using namespace otsimu::bench;

namespace {

struct Known {
  double rest_s = 60.0, motion_s = 180.0;
  double gyro_density = 1.2e-4;    // [rad/s/sqrt(Hz)]
  double gyro_random_walk = 1e-6;  // [rad/s^2/sqrt(Hz)]: not seen in a minute
  double accel_density = 2.5e-3;   // [m/s^2/sqrt(Hz)]
  double offset_s = 0.007;         // IMU stamps late by this
  Vec3 mounting_error_deg = Vec3(0.3, -0.2, 0.25);  // what the given R_MI2 is off by
  Vec3 scale = Vec3(0.004, -0.003, 0.002);
  double ots_sigma_deg = 0.03;
  double ots_per_deg_s = 0.01;     // sigma doubles at 100 deg/s
  double dropout = 0.04;
  double imu_rate = 200.0, ots_rate = 20.0;
  // A real rig in motion (off by default): the OTS's correlated error, a bias change at the rest's
  // end, a fixed non-orthogonality.
  double ots_correlated_deg = 0.0, ots_correlated_tau_s = 0.3;
  Vec3 bias_step_deg_s = Vec3::Zero();
  Vec3 nonorthogonality = Vec3::Zero();
};

// Body rate of the marker during the motion: three sines per axis, about 1.5 rad/s RMS.
Vec3 omega_M(double t) {
  return Vec3(std::sin(0.9 * t) + 0.5 * std::sin(2.3 * t + 1), std::sin(1.3 * t + 2) + 0.4 * std::sin(3.1 * t),
              std::sin(0.7 * t + 0.5) + 0.6 * std::sin(1.9 * t + 2.5));
}

struct Simulated {
  Recording rec;
  Quat q_MI2_true, q_MI2_given;
};

Simulated simulate(const Known& k, std::uint64_t seed) {
  // The truth at 1 kHz: still for rest_s, then the sines (ramped in over 1 s so the rate is continuous).
  TruthTrajectory truth;
  truth.dt_ns = 1'000'000;
  truth.rig = sensors::AxisRotationScene::default_rig();
  truth.rig.gravity_dir_O = -Vec3::UnitZ();
  const Quat q_MI2 = so3::exp_quat(Vec3(20, -35, 50) * kRadPerDeg);
  truth.rig.q_MI2 = q_MI2;
  const double h = 1e-3;
  const auto steps = static_cast<std::size_t>((k.rest_s + k.motion_s) / h) + 1;
  const auto rate = [&](double t) {
    if (t <= k.rest_s) return Vec3(Vec3::Zero());
    const double ramp = std::min(1.0, t - k.rest_s);
    return Vec3(ramp * ramp * omega_M(t - k.rest_s));
  };
  Quat q = so3::exp_quat(Vec3(0.2, -0.3, 0.1));
  truth.samples.resize(steps);
  for (std::size_t i = 0; i < steps; ++i) {
    const double t = static_cast<double>(i) * h;
    if (i > 0) q = (q * so3::exp_quat(rate(t - 0.5 * h) * h)).normalized();
    TruthSample& s = truth.samples[i];
    s.t_ns = static_cast<TimeNs>(i) * truth.dt_ns;
    s.q_OM = q;
    s.p_OM_O = Vec3(0, 0, 1);
    s.q_OI2 = (q * q_MI2).normalized();
    s.omega_I2_I2 = q_MI2.conjugate() * rate(t);
    s.f_I2_I2 = s.q_OI2.conjugate() * Vec3(0, 0, kStandardGravity);  // still marker centre: f = -g
    s.f_I1_I1 = Vec3(0, 0, kStandardGravity);
  }
  sensors::SensorSuiteParams p;
  p.imu1 = sensors::ImuParams::ideal(k.imu_rate);
  p.imu2 = sensors::ImuParams::ideal(k.imu_rate);
  p.imu2.gyroscope_noise_density = k.gyro_density;
  p.imu2.gyroscope_random_walk = k.gyro_random_walk;
  p.imu2.accelerometer_noise_density = k.accel_density;
  p.imu2.gyro.turn_on_bias = Vec3(0.01, -0.005, 0.02);
  p.imu2.gyro.scale_factor = k.scale;
  p.imu2.clock_offset_s = k.offset_s;
  p.imu2.gyro.bias_change.step = k.bias_step_deg_s * kRadPerDeg;
  p.imu2.gyro.bias_change.step_time_s = k.rest_s;
  p.imu2.gyro.nonorthogonality = k.nonorthogonality;
  p.ots.correlated_sigma_rad = k.ots_correlated_deg * kRadPerDeg;
  p.ots.correlated_tau_s = k.ots_correlated_tau_s;
  p.ots.rate_hz = k.ots_rate;
  p.ots.mode = sensors::OtsNoiseMode::pose;
  p.ots.pose_orientation_sigma_deg = k.ots_sigma_deg;
  p.ots.motion_noise_per_rad_s = k.ots_per_deg_s * kDegPerRad;
  p.ots.latency_s = 0;
  p.ots.arrival_jitter_s = 0;
  p.ots.occlusion.volume.enabled = false;
  p.ots.occlusion.dropout.frame_probability = k.dropout;
  const sensors::SensorRun run = sensors::simulate_sensors(truth, p, seed, 0);
  Simulated out;
  out.rec.stream = run.stream;
  out.rec.t0_ns = std::min(run.stream.imu.front().t_ns, run.stream.ots.front().t_ns);
  out.q_MI2_true = q_MI2;
  // The given calibration: the filters are given Exp(-error) R_MI2 (CalibrationSpec::mounting_error_deg).
  out.q_MI2_given = (so3::exp_quat(-k.mounting_error_deg * kRadPerDeg) * q_MI2).normalized();
  return out;
}

// characterise() on a simulated recording with the rest and the given R_MI2 the simulation used.
Characterisation characterise_known(const Simulated& sim, const Known& k) {
  CharacteriseSettings set;
  set.rest_s = k.rest_s;
  set.q_MI2 = sim.q_MI2_given;
  return characterise(sim.rec, set, "simulated");
}

std::string warnings_text(const Characterisation& c) {
  std::string s;
  for (const std::string& w : c.warnings) s += w + "\n";
  return s;
}

const FittedFigure& figure(const Characterisation& c, const std::string& key) {
  for (const FittedFigure& f : c.figures)
    if (f.key == key) return f;
  FAIL("no figure " << key);
  throw std::logic_error("unreachable");
}

}  // namespace

TEST_CASE("characterise recovers a simulated rig's noise densities, offset, mounting and OTS noise growth",
          "[characterise]") {
  const Known k;
  for (const std::uint64_t seed : {1u, 2u}) {
    const Simulated sim = simulate(k, seed);
    const Characterisation c = characterise_known(sim, k);
    INFO("seed " << seed << "\n" << characterise_table(c) << warnings_text(c));
    // Noise densities within 10 %.
    CHECK(c.imu2.gyroscope_noise_density == Approx(k.gyro_density).epsilon(0.10));
    CHECK(c.imu2.accelerometer_noise_density == Approx(k.accel_density).epsilon(0.10));
    CHECK(figure(c, "imu2.gyroscope_noise_density").sigma[0] < 0.05 * k.gyro_density);
    // The gyro's own high-frequency noise: the density at rest within 10 % per axis; in a motion
    // that adds little at 200 Hz, a bound near it, so a white gyro term is never called more than
    // the sensor's noise.
    for (int i = 0; i < 3; ++i) {
      CHECK(c.gyro_hf_rest.density[i] == Approx(k.gyro_density).epsilon(0.10));
      CHECK(c.gyro_hf_motion.density[i] >= 0.9 * k.gyro_density);
      CHECK(c.gyro_hf_motion.density[i] <= 1.3 * k.gyro_density);
    }
    CHECK(c.gyro_hf_bound_density <= 1.3 * k.gyro_density);
    // The simulated gyro has no g-sensitivity, and the fit sees none (the force turns with the marker).
    REQUIRE(c.g_sensitivity);
    CHECK_FALSE(c.g_sensitivity->significant);
    CHECK(c.g_sensitivity->K_sigma.maxCoeff() * kDegPerRad * kStandardGravity < 0.05);
    // 1e-6 rad/s^2/sqrt(Hz) of random walk is not seen in 60 s: left out, with a warning.
    CHECK_FALSE(figure(c, "imu2.gyroscope_random_walk").written);
    // The time offset within 1 ms, and its sigma says so.
    REQUIRE(figure(c, "imu2.clock_offset_ms").written);
    CHECK(std::abs(c.imu2.clock_offset_s - k.offset_s) < 1e-3);
    CHECK(std::abs(c.imu2.clock_offset_s - k.offset_s) < 4 * figure(c, "imu2.clock_offset_ms").sigma[0] * 1e-3 + 2e-4);
    // The mounting within 0.1 deg, the gyro scale within 0.1 %.
    REQUIRE(figure(c, "calibration.mounting_error_deg").written);
    CHECK((c.calibration.mounting_error_deg - k.mounting_error_deg).norm() < 0.1);
    CHECK((c.imu2.gyro.scale_factor - k.scale).cwiseAbs().maxCoeff() < 1e-3);
    // The OTS pose model: sigma0 within 15 %, the growth with speed within 20 %.
    CHECK(c.ots.model == OtsSpec::Model::kPose);
    CHECK(c.ots.orientation_noise_deg == Approx(k.ots_sigma_deg).epsilon(0.15));
    CHECK(c.ots.motion_noise_per_deg_s == Approx(k.ots_per_deg_s).epsilon(0.20));
    // Rates and drop-outs.
    CHECK(c.imu2.rate_hz == Approx(k.imu_rate).epsilon(1e-6));
    CHECK(c.ots.rate_hz == Approx(k.ots_rate).epsilon(1e-6));
    CHECK(std::abs(c.occlusion.dropout_probability - k.dropout) < 4 * c.dropouts.sigma);
    CHECK(c.dropouts.sigma < 0.01);
    // The fragment loads, and a scenario that includes it gets the figures.
    const std::string yaml = characterised_yaml(c);
    REQUIRE_NOTHROW(check_fragment_loads(yaml));
    testing::TempDir d("characterise");
    d.write("characterised.yaml", yaml);
    const auto v = load_scenario(d.write("twin.yaml", "name: twin\ninclude: characterised.yaml\n"));
    REQUIRE(v.size() == 1u);
    const Scenario& s = v.front();
    CHECK(s.imu2.gyroscope_noise_density == Approx(c.imu2.gyroscope_noise_density).epsilon(1e-5));
    CHECK(s.imu2.clock_offset_s == Approx(c.imu2.clock_offset_s).epsilon(1e-5));
    CHECK(s.ots.model == OtsSpec::Model::kPose);
    CHECK(s.ots.motion_noise_per_deg_s == Approx(c.ots.motion_noise_per_deg_s).epsilon(1e-5));
    CHECK((s.calibration.mounting_error_deg - c.calibration.mounting_error_deg).norm() < 1e-5);
    CHECK(s.occlusion.dropout_probability == Approx(c.occlusion.dropout_probability).epsilon(1e-5));
    CHECK((s.imu2.gyro.scale_factor - c.imu2.gyro.scale_factor).norm() < 1e-8);
    CHECK(s.imu2.gyroscope_random_walk == sensors::ImuParams{}.gyroscope_random_walk);  // not fitted: default
  }
}

TEST_CASE("characterise recovers a rig's correlated OTS error, bias change and non-orthogonality in motion",
          "[characterise]") {
  Known k;
  k.ots_correlated_deg = 0.06;
  k.bias_step_deg_s = Vec3(0.05, -0.03, 0.02);
  k.nonorthogonality = Vec3(0.002, -0.001, 0.0015);
  k.motion_s = 300;
  k.dropout = 0.0;
  const Characterisation c = characterise_known(simulate(k, 41), k);
  INFO(characterise_table(c) << warnings_text(c));
  REQUIRE(c.disagreement);
  // The correlated OTS error within 20 %, its correlation time inside the fitted range.
  REQUIRE(figure(c, "ots.correlated_noise_deg").written);
  CHECK(c.ots.correlated_noise_deg == Approx(k.ots_correlated_deg).epsilon(0.20));
  CHECK(c.disagreement->ots_correlated.tau_lo_s <= k.ots_correlated_tau_s);
  CHECK(c.disagreement->ots_correlated.tau_hi_s >= k.ots_correlated_tau_s);
  // The bias change within 0.02 deg/s per axis and 4 of its sigmas (five parts' scatter: a sigma
  // itself uncertain by about a third), at the rest's end.
  const FittedFigure& step = figure(c, "imu2.gyro.bias_step_deg_s");
  REQUIRE(step.written);
  for (int i = 0; i < 3; ++i) {
    const double e = std::abs(c.imu2.gyro.bias_change.step[i] * kDegPerRad - k.bias_step_deg_s[i]);
    CHECK(e < 4 * step.sigma[static_cast<std::size_t>(i)]);
    CHECK(e < 0.02);
  }
  CHECK(c.imu2.gyro.bias_change.step_time_s == Approx(k.rest_s).margin(0.5));
  // The non-orthogonality within 0.05 %, written with no per-run draw.
  CHECK((c.imu2.gyro.nonorthogonality - k.nonorthogonality).cwiseAbs().maxCoeff() < 5e-4);
  CHECK(c.imu2.gyro.misalignment_sigma_rad == 0.0);
  // The gyro's white noise in motion is the rest's here: not superseded.
  CHECK(c.imu2.gyroscope_noise_density == Approx(k.gyro_density).epsilon(0.10));
  const std::string yaml = characterised_yaml(c);
  CHECK(yaml.find("correlated_noise_tau_s:") != std::string::npos);
  CHECK(yaml.find("nonorthogonality:") != std::string::npos);
  CHECK_NOTHROW(check_fragment_loads(yaml));
}

TEST_CASE("characterise leaves out what a recording cannot show and refuses a rest too short", "[characterise]") {
  Known k;
  k.motion_s = 60;
  Simulated sim = simulate(k, 5);
  CharacteriseSettings set;
  set.rest_s = 2.0;  // 400 samples
  CHECK_THROWS_WITH(characterise(sim.rec, set, "simulated"), Catch::Contains("holds 401 IMU2 samples") ||
                                                                Catch::Contains("needs at least 1000"));
  // No rotation: a still recording gives no offset, no mounting and no OTS growth, with warnings.
  k.motion_s = 0.0;
  k.rest_s = 60;
  sim = simulate(k, 6);
  set.rest_s = 50.0;
  const Characterisation c = characterise(sim.rec, set, "simulated");
  INFO(characterise_table(c) << json_pretty(motion_calibration_json(c.motion)));
  CHECK_FALSE(figure(c, "imu2.clock_offset_ms").written);
  CHECK_FALSE(figure(c, "calibration.mounting_error_deg").written);
  CHECK_FALSE(c.warnings.empty());
  const std::string yaml = characterised_yaml(c);
  CHECK(yaml.find("\n  clock_offset_ms:") == std::string::npos);
  CHECK(yaml.find("\n  mounting_error_deg:") == std::string::npos);
  CHECK(yaml.find("# not written: imu2.clock_offset_ms") != std::string::npos);
  CHECK_NOTHROW(check_fragment_loads(yaml));
  // A white noise no IMU has at rest (a rest that is not still, or wrong units) is an error.
  k.gyro_density = 0.2;
  sim = simulate(k, 7);
  CHECK_THROWS_WITH(characterise(sim.rec, set, "simulated"), Catch::Contains("gyroscope white noise over the rest") &&
                                                                Catch::Contains("beyond any IMU at rest"));
}


TEST_CASE("characterise writes the gyro random walk when a long still start resolves it", "[characterise]") {
  Known k;
  k.rest_s = 1200;
  k.motion_s = 0;
  k.imu_rate = 100;
  k.gyro_random_walk = 2e-5;
  const Simulated sim = simulate(k, 8);
  CharacteriseSettings set;
  set.rest_s = 1190.0;
  const Characterisation c = characterise(sim.rec, set, "simulated");
  const FittedFigure& f = figure(c, "imu2.gyroscope_random_walk");
  INFO(characterise_table(c));
  REQUIRE(f.written);
  CHECK(c.imu2.gyroscope_random_walk == Approx(k.gyro_random_walk).epsilon(0.3));
  CHECK(std::abs(c.imu2.gyroscope_random_walk - k.gyro_random_walk) < 3 * f.sigma[0]);
  CHECK(c.imu2.gyroscope_noise_density == Approx(k.gyro_density).epsilon(0.05));
  CHECK(characterised_yaml(c).find("\n  gyroscope_random_walk: ") != std::string::npos);
  // No Gauss-Markov bias was simulated: the curve's floor is where N and K cross, not a bias instability.
  CHECK_FALSE(figure(c, "imu2.gyro.bias_instability_deg_s").written);
}
