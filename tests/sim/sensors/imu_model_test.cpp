#include <catch2/catch.hpp>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "fusion/characterisation/allan.hpp"
#include "fusion/so3.hpp"
#include "sim/sensors/analytic_trajectory.hpp"
#include "sim/sensors/imu_model.hpp"

using namespace otsimu;
using namespace otsimu::sensors;
namespace ch = otsimu::characterisation;

namespace {

// Static readings straight from the model (no truth trajectory needed for hours of data).
struct StaticRecord {
  std::vector<double> gyro_x, accel_z;
};

StaticRecord record_static(const ImuParams& p, std::size_t n, std::uint64_t seed) {
  ImuModel imu(p, ImuId::I2, Rng::for_stream(seed, 0, "imu2"));
  StaticRecord r;
  r.gyro_x.reserve(n);
  r.accel_z.reserve(n);
  const TimeNs dt = imu.period_ns();
  const Vec3 f(0, 0, kStandardGravity);
  for (std::size_t k = 1; k <= n; ++k) {
    const ImuSample s = imu.measure(static_cast<TimeNs>(k) * dt, Vec3::Zero(), f);
    r.gyro_x.push_back(s.gyro_rad_s.x());
    r.accel_z.push_back(s.accel_m_s2.z());
  }
  return r;
}

void check_allan_recovery(const ImuParams& p, std::size_t n, double tol) {
  const StaticRecord r = record_static(p, n, 11);
  const double tau0 = 1.0 / p.rate_hz;
  const auto gyro_fit = ch::fit_allan_noise(ch::overlapping_adev_curve(r.gyro_x, tau0));
  const auto accel_fit = ch::fit_allan_noise(ch::overlapping_adev_curve(r.accel_z, tau0));
  INFO("gyro N " << gyro_fit.white_density << " K " << gyro_fit.random_walk << "; accel N "
                 << accel_fit.white_density << " K " << accel_fit.random_walk);
  CHECK(gyro_fit.white_density == Approx(p.gyroscope_noise_density).epsilon(tol));
  CHECK(gyro_fit.random_walk == Approx(p.gyroscope_random_walk).epsilon(tol));
  CHECK(accel_fit.white_density == Approx(p.accelerometer_noise_density).epsilon(tol));
  CHECK(accel_fit.random_walk == Approx(p.accelerometer_random_walk).epsilon(tol));
}

}  // namespace

TEST_CASE("Allan deviation of a static IMU recovers white noise density and random walk", "[imu][allan]") {
  // White noise and random walk only (bias instability would add its own bump). The paper's gyro
  // density with a random walk large enough that the crossover tau_c = sqrt(3) N / K (1.5 s for
  // the gyro, 2.5 s for the accelerometer) lies two decades inside the 10^4 s record, so both
  // slopes are well sampled in a quick test.
  ImuParams p = ImuParams::ideal(100.0);
  p.gyroscope_noise_density = 0.005 * kRadPerDeg;
  p.gyroscope_random_walk = 1e-4;
  p.accelerometer_noise_density = 300e-6 * kStandardGravity;
  p.accelerometer_random_walk = 2e-3;
  check_allan_recovery(p, 1'000'000, 0.10);
}

TEST_CASE("Allan deviation recovers the default noise figures from a long static record", "[imu][allan][slow]") {
  // Defaults: gyro K = 2e-6 puts the crossover at 75 s, so it takes ~55 h of data (2e7 readings).
  ImuParams p = ImuParams::ideal(100.0);
  const ImuParams d;
  p.gyroscope_noise_density = d.gyroscope_noise_density;
  p.gyroscope_random_walk = d.gyroscope_random_walk;
  p.accelerometer_noise_density = d.accelerometer_noise_density;
  p.accelerometer_random_walk = d.accelerometer_random_walk;
  check_allan_recovery(p, 20'000'000, 0.10);
}

TEST_CASE("White noise sigma per reading is density / sqrt(dt)", "[imu]") {
  ImuParams p = ImuParams::ideal(100.0);
  p.gyroscope_noise_density = 0.005 * kRadPerDeg;
  const StaticRecord r = record_static(p, 100'000, 3);
  double ss = 0;
  for (double v : r.gyro_x) ss += v * v;
  // 0.005 deg/s/sqrt(Hz) * sqrt(100 Hz) = 0.05 deg/s, the paper's figure (sd of the estimate 0.22 %).
  CHECK(std::sqrt(ss / static_cast<double>(r.gyro_x.size())) == Approx(0.05 * kRadPerDeg).epsilon(0.01));
}

TEST_CASE("Turn-on bias, scale factor and misalignment show up as configured", "[imu]") {
  ImuParams p = ImuParams::ideal(100.0);
  p.gyro.turn_on_bias = Vec3(0.01, -0.02, 0.03);
  p.gyro.scale_factor = Vec3(0.01, -0.02, 0.005);
  p.gyro.misalignment << 0, 0.003, -0.002, 0.001, 0, 0.004, -0.005, 0.002, 0;
  p.accel.turn_on_bias = Vec3(0.3, -0.2, 0.5);
  p.accel.scale_factor = Vec3(-0.01, 0.02, 0.0);
  ImuModel imu(p, ImuId::I1, Rng::for_stream(1, 0, "imu1"));
  const Vec3 w(0.5, -1.0, 2.0), f(1.0, 2.0, 9.0);
  const ImuSample s = imu.measure(10'000'000, w, f);
  // Expected by hand: y = diag(1 + s) (I + A) x + b.
  const Mat3 Tg = Vec3(1.01, 0.98, 1.005).asDiagonal() * (Mat3::Identity() + p.gyro.misalignment);
  CHECK((s.gyro_rad_s - (Tg * w + p.gyro.turn_on_bias)).norm() < 1e-14);
  const Vec3 a_expect(0.99 * 1.0 + 0.3, 1.02 * 2.0 - 0.2, 9.0 + 0.5);
  CHECK((s.accel_m_s2 - a_expect).norm() < 1e-14);
  CHECK(s.imu == ImuId::I1);
  CHECK((imu.turn_on().gyro_matrix() - Tg).norm() < 1e-15);

  // Drawn per run: over 2000 runs the drawn values have the configured sigma (sd of a sample
  // sd from 2000 draws is 1.6 %), zero mean, and the fixed part adds.
  ImuParams q = ImuParams::ideal(100.0);
  q.gyro.turn_on_bias = Vec3(0.1, 0, 0);
  q.gyro.turn_on_bias_sigma = Vec3(0.01, 0.02, 0.04);
  q.accel.scale_factor_sigma = Vec3::Constant(0.01);
  q.gyro.misalignment_sigma_rad = 0.006;
  const int runs = 2000;
  Vec3 sum = Vec3::Zero(), sum2 = Vec3::Zero();
  double ss_scale = 0, ss_mis = 0;
  for (int run = 0; run < runs; ++run) {
    ImuModel m(q, ImuId::I2, Rng::for_stream(99, static_cast<std::uint64_t>(run), "imu2"));
    const Vec3 b = m.turn_on().gyro_bias - q.gyro.turn_on_bias;
    sum += b;
    sum2 += b.cwiseAbs2();
    ss_scale += m.turn_on().accel_scale.squaredNorm();
    ss_mis += m.turn_on().gyro_misalignment.squaredNorm();
    CHECK(m.turn_on().gyro_misalignment.diagonal().isZero(0.0));
    // The reading at zero input is exactly the drawn bias.
    if (run < 5) CHECK((m.measure(10'000'000, Vec3::Zero(), Vec3::Zero()).gyro_rad_s - m.turn_on().gyro_bias).norm() < 1e-15);
  }
  const Vec3 sd = (sum2 / runs).cwiseSqrt();
  for (int i = 0; i < 3; ++i) {
    CHECK(sd[i] == Approx(q.gyro.turn_on_bias_sigma[i]).epsilon(0.06));
    CHECK(std::abs(sum[i] / runs) < 4 * q.gyro.turn_on_bias_sigma[i] / std::sqrt(runs));
  }
  CHECK(std::sqrt(ss_scale / (3.0 * runs)) == Approx(0.01).epsilon(0.04));  // 6000 draws
  CHECK(std::sqrt(ss_mis / (6.0 * runs)) == Approx(0.006).epsilon(0.03));   // 12000 draws
}

TEST_CASE("Quantisation rounds to the LSB and saturation clips at the range", "[imu]") {
  ImuParams p = ImuParams::ideal(100.0);
  p.gyro.quantisation = 0.001;
  p.gyro.range = 0.5;
  p.gyroscope_noise_density = 0.002;  // noise so that many codes are exercised
  ImuModel imu(p, ImuId::I2, Rng::for_stream(5, 0, "imu2"));
  for (int k = 1; k <= 2000; ++k) {
    const Vec3 w(0.1234567, -0.3, 0.49995 + 1e-5 * (k % 7));
    const ImuSample s = imu.measure(static_cast<TimeNs>(k) * 10'000'000, w, Vec3::Zero());
    for (int i = 0; i < 3; ++i) {
      const double codes = s.gyro_rad_s[i] / 0.001;
      REQUIRE(std::abs(codes - std::nearbyint(codes)) < 1e-9);
      REQUIRE(std::abs(s.gyro_rad_s[i]) <= 0.5 + 1e-12);
    }
  }
  // Far beyond the range: pinned to +-range.
  const ImuSample big = imu.measure(30'000'000'000, Vec3(3.0, -3.0, 0.0), Vec3::Zero());
  CHECK(big.gyro_rad_s.x() == Approx(0.5).margin(1e-12));
  CHECK(big.gyro_rad_s.y() == Approx(-0.5).margin(1e-12));
  // Without noise the reading is the nearest code: 0.1234567 -> 0.123.
  ImuParams q = ImuParams::ideal(100.0);
  q.gyro.quantisation = 0.001;
  ImuModel exact(q, ImuId::I2, Rng(1));
  CHECK(exact.measure(10'000'000, Vec3(0.1234567, -0.0126, 0.0), Vec3::Zero()).gyro_rad_s.x() == Approx(0.123).margin(1e-15));
  CHECK(exact.measure(20'000'000, Vec3(0.1234567, -0.0126, 0.0), Vec3::Zero()).gyro_rad_s.y() == Approx(-0.013).margin(1e-15));
}

TEST_CASE("Readings average the 1 kHz truth over their interval", "[imu]") {
  // Rotation about a fixed axis n: omega_I2(t) = u * theta_dot(t) with a constant u = R_I2O n,
  // so the mean over (t - dt, t] is u (theta(t) - theta(t - dt)) / dt exactly. The trapezoid on
  // the 1 ms truth errs by dt_truth^2 / 12 * theta''' ~ 3e-8 rad/s; a point sample would be off
  // by ~theta'' dt / 2 ~ 1.4e-3 rad/s, so the check tells the two apart.
  const AxisRotationScene scene;
  const double A = 10.0 * kRadPerDeg, T = 5.0;
  const AngleProfile angle = sine_profile(A, T);
  const TruthTrajectory traj = make_axis_rotation(scene, angle, 3.0);
  ImuModel imu(ImuParams::ideal(100.0), ImuId::I2, Rng(3));
  const std::vector<ImuSample> s = imu.simulate(traj);
  REQUIRE(s.size() == 300);
  CHECK(s.front().t_ns == 10'000'000);
  CHECK(s.back().t_ns == 3'000'000'000);
  const Vec3 u = (scene.q_OM0 * scene.rig.q_MI2).conjugate() * scene.rig.stage_axis_O;
  double worst = 0, worst_point = 0;
  for (const ImuSample& r : s) {
    const double t = ns_to_s(r.t_ns);
    const Vec3 expect = u * (angle(t).angle_rad - angle(t - 0.01).angle_rad) / 0.01;
    worst = std::max(worst, (r.gyro_rad_s - expect).norm());
    worst_point = std::max(worst_point, (u * angle(t).rate_rad_s - expect).norm());
  }
  CHECK(worst < 1e-7);
  CHECK(worst_point > 1e-3);

  // With averaging off the reading is the truth at the stamp.
  ImuParams p = ImuParams::ideal(100.0);
  p.average_over_interval = false;
  ImuModel point(p, ImuId::I2, Rng(3));
  const std::vector<ImuSample> sp = point.simulate(traj);
  CHECK((sp[41].gyro_rad_s - traj.samples[420].omega_I2_I2).norm() < 1e-15);

  // A period that is not a whole number of truth steps is refused.
  CHECK_THROWS_AS(ImuModel(ImuParams::ideal(300.0), ImuId::I2, Rng(1)).simulate(traj), std::invalid_argument);
}

TEST_CASE("A deterministic bias step and ramp appear at their times", "[imu]") {
  ImuParams p = ImuParams::ideal(100.0);
  p.gyro.bias_change.step_time_s = 2.0;
  p.gyro.bias_change.step = Vec3(0, 0, 0.05 * kRadPerDeg);
  p.gyro.bias_change.ramp_start_s = 1.0;
  p.gyro.bias_change.ramp_end_s = 3.0;
  p.gyro.bias_change.ramp_rate = Vec3(1e-4, 0, 0);
  ImuModel imu(p, ImuId::I2, Rng(8));
  ImuBiasSample b;
  auto at = [&](double t) { return imu.measure(s_to_ns(t), Vec3::Zero(), Vec3::Zero(), &b).gyro_rad_s; };
  CHECK(at(0.5).norm() == 0.0);
  CHECK(at(1.99).z() == 0.0);
  CHECK(at(2.0).z() == Approx(0.05 * kRadPerDeg));
  CHECK(at(2.5).x() == Approx(1.5e-4));
  CHECK(at(10.0).x() == Approx(2e-4));  // held after ramp_end_s
  CHECK((b.gyro_rad_s - Vec3(2e-4, 0, 0.05 * kRadPerDeg)).norm() < 1e-15);
  CHECK(b.t_ns == s_to_ns(10.0));
}

TEST_CASE("Bias random walk and Gauss-Markov grow as configured", "[imu]") {
  // Over 400 runs of 1000 readings (10 s): random walk variance K^2 t; Gauss-Markov stationary
  // sigma and lag-t correlation exp(-t / tau). Sample-variance sd with 400 runs is 7 %.
  ImuParams p = ImuParams::ideal(100.0);
  p.gyroscope_random_walk = 1e-4;
  p.accel.bias_instability_sigma = Vec3::Constant(0.01);
  p.accel.bias_instability_tau_s = Vec3::Constant(5.0);
  const int runs = 400;
  double s_rw = 0, s_gm0 = 0, s_gm1 = 0, s_gm01 = 0;
  for (int run = 0; run < runs; ++run) {
    ImuModel imu(p, ImuId::I2, Rng::for_stream(4, static_cast<std::uint64_t>(run), "imu2"));
    ImuBiasSample b0, b;
    for (int k = 1; k <= 1001; ++k) imu.measure(static_cast<TimeNs>(k) * 10'000'000, Vec3::Zero(), Vec3::Zero(), k == 1 ? &b0 : &b);
    s_rw += b.gyro_rad_s.x() * b.gyro_rad_s.x();
    s_gm0 += b0.accel_m_s2.x() * b0.accel_m_s2.x();
    s_gm1 += b.accel_m_s2.x() * b.accel_m_s2.x();
    s_gm01 += b0.accel_m_s2.x() * b.accel_m_s2.x();
  }
  CHECK(std::sqrt(s_rw / runs) == Approx(1e-4 * std::sqrt(10.0)).epsilon(0.12));
  CHECK(std::sqrt(s_gm0 / runs) == Approx(0.01).epsilon(0.12));
  CHECK(std::sqrt(s_gm1 / runs) == Approx(0.01).epsilon(0.12));
  // Correlation after 10 s = exp(-2) = 0.135; sd of a correlation estimate ~ 1/sqrt(400) = 0.05.
  CHECK(s_gm01 / std::sqrt(s_gm0 * s_gm1) == Approx(std::exp(-2.0)).margin(0.15));
}

TEST_CASE("Skipped intervals between static poses are one exact bias step", "[imu]") {
  // The same process as above, but the 1000 intervals between the first and the last reading
  // skipped in one step (simulate_static between calibration poses): the same variances and
  // correlation within the same resolution.
  ImuParams p = ImuParams::ideal(100.0);
  p.gyroscope_random_walk = 1e-4;
  p.accel.bias_instability_sigma = Vec3::Constant(0.01);
  p.accel.bias_instability_tau_s = Vec3::Constant(5.0);
  const int runs = 400;
  double s_rw = 0, s_gm0 = 0, s_gm1 = 0, s_gm01 = 0;
  for (int run = 0; run < runs; ++run) {
    StaticTruth truth;
    truth.poses.resize(2);
    truth.poses[0].start_ns = 10'000'000;
    truth.poses[0].end_ns = 20'000'000;  // the reading at k = 1 only
    truth.poses[1].start_ns = 10'010'000'000;
    truth.poses[1].end_ns = 10'020'000'000;  // k = 1001 only
    ImuModel imu(p, ImuId::I2, Rng::for_stream(4, static_cast<std::uint64_t>(run), "imu2"));
    std::vector<ImuBiasSample> b;
    const std::vector<ImuSample> out = imu.simulate_static(truth, &b);
    REQUIRE(out.size() == 2);
    REQUIRE(out[1].t_ns == 10'010'000'000);
    s_rw += b[1].gyro_rad_s.x() * b[1].gyro_rad_s.x();
    s_gm0 += b[0].accel_m_s2.x() * b[0].accel_m_s2.x();
    s_gm1 += b[1].accel_m_s2.x() * b[1].accel_m_s2.x();
    s_gm01 += b[0].accel_m_s2.x() * b[1].accel_m_s2.x();
  }
  CHECK(std::sqrt(s_rw / runs) == Approx(1e-4 * std::sqrt(10.0)).epsilon(0.12));
  CHECK(std::sqrt(s_gm0 / runs) == Approx(0.01).epsilon(0.12));
  CHECK(std::sqrt(s_gm1 / runs) == Approx(0.01).epsilon(0.12));
  CHECK(s_gm01 / std::sqrt(s_gm0 * s_gm1) == Approx(std::exp(-2.0)).margin(0.15));
}

TEST_CASE("Static poses without gaps give the dense stream of the same truth", "[imu]") {
  // One static pose over the whole record: no interval is skipped, so simulate_static draws the
  // same numbers in the same order as simulate() over a dense constant trajectory.
  ImuParams p;  // every default error term on
  p.average_over_interval = false;
  const Vec3 w(0.01, -0.02, 0.005), f(0.3, -9.7, 1.1);
  TruthTrajectory dense;
  dense.dt_ns = 10'000'000;
  for (int k = 0; k <= 300; ++k) {
    TruthSample& x = dense.samples.emplace_back();
    x.t_ns = k * dense.dt_ns;
    x.omega_I2_I2 = w;
    x.f_I2_I2 = f;
  }
  StaticTruth still;
  StaticPoseTruth& pose = still.poses.emplace_back();
  pose.start_ns = 0;
  pose.end_ns = 300 * dense.dt_ns + 1;
  pose.sample = dense.samples.front();
  ImuModel a(p, ImuId::I2, Rng::for_stream(9, 3, "imu2"));
  ImuModel b(p, ImuId::I2, Rng::for_stream(9, 3, "imu2"));
  const std::vector<ImuSample> x = a.simulate(dense);
  const std::vector<ImuSample> y = b.simulate_static(still);
  REQUIRE(x.size() == 300);
  REQUIRE(y.size() == x.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    CHECK(y[i].t_ns == x[i].t_ns);
    CHECK(y[i].gyro_rad_s == x[i].gyro_rad_s);
    CHECK(y[i].accel_m_s2 == x[i].accel_m_s2);
  }
  // Poses out of order are an error, not a silent stream.
  StaticTruth bad = still;
  bad.poses.push_back(still.poses.front());
  CHECK_THROWS_WITH(b.simulate_static(bad), Catch::Contains("time order"));
}

TEST_CASE("Sample-time jitter moves the stamps and not the readings", "[imu][real-rig]") {
  ImuParams p;
  ImuParams jittery = p;
  jittery.timestamp_jitter_s = 0.5e-3;
  ImuModel a(p, ImuId::I2, Rng::for_stream(3, 1, "imu2"));
  ImuModel b(jittery, ImuId::I2, Rng::for_stream(3, 1, "imu2"));
  const int n = 4000;
  double sq = 0;
  TimeNs prev = 0;
  bool ordered = true, same_values = true;
  for (int k = 1; k <= n; ++k) {
    const TimeNs t = static_cast<TimeNs>(k) * 10'000'000;
    const Vec3 w(0.1, 0.0, -0.2), f(0, 0, kStandardGravity);
    const ImuSample x = a.measure(t, w, f);
    const ImuSample y = b.measure(t, w, f);
    same_values = same_values && x.gyro_rad_s == y.gyro_rad_s && x.accel_m_s2 == y.accel_m_s2;
    CHECK(x.t_ns == t);
    const double d = static_cast<double>(y.t_ns - t);
    sq += d * d;
    ordered = ordered && (k == 1 || y.t_ns > prev);
    prev = y.t_ns;
  }
  CHECK(same_values);
  CHECK(ordered);
  CHECK(std::sqrt(sq / n) == Approx(0.5e6).epsilon(0.05));  // ns; 4000 draws resolve sigma to ~1 %
  jittery.timestamp_jitter_s = -1e-3;
  CHECK_THROWS_WITH(ImuModel(jittery, ImuId::I2, Rng(1)), Catch::Contains("timestamp_jitter_s"));
}

TEST_CASE("Default accelerometer errors reproduce the paper's Table 2", "[imu][paper]") {
  // 60 static poses spread over the sphere, one reading each (as imu_model.cpp's derivation
  // assumes), RMS of |a| - g0 before and after removing the true DC bias, averaged (as RMS^2)
  // over 1000 runs. Expected from the defaults (derivation in imu_model.cpp):
  //   before^2 ~ sum(sigma_b^2) / 3 + after^2 = (0.06^2 + 0.06^2 + 0.08^2) / 3 + after^2
  //   after^2 ~ 0.6 sigma_s^2 + 0.4 sigma_A^2 + sigma_n^2 (+ LSB^2 / 12)
  const ImuParams d;
  const double g0 = kStandardGravity;
  const double sn = d.accelerometer_noise_density * std::sqrt(d.rate_hz) / g0;
  const double after_pred = std::sqrt(0.6 * 1e-4 + 0.4 * 0.006 * 0.006 + sn * sn +
                                      std::pow(d.accel.quantisation / g0, 2) / 12.0);
  const double before_pred = std::sqrt((0.06 * 0.06 + 0.06 * 0.06 + 0.08 * 0.08) / 3.0 + after_pred * after_pred);
  const int runs = 1000, poses = 60;
  double sum_before = 0, sum_after = 0;
  Rng pose_rng(12345);
  for (int run = 0; run < runs; ++run) {
    ImuModel imu(d, ImuId::I2, Rng::for_stream(77, static_cast<std::uint64_t>(run), "imu2"));
    double sb = 0, sa = 0;
    for (int k = 1; k <= poses; ++k) {
      Vec3 u(pose_rng.normal(), pose_rng.normal(), pose_rng.normal());
      u.normalize();
      ImuBiasSample b;
      const Vec3 a = imu.measure(static_cast<TimeNs>(k) * 10'000'000, Vec3::Zero(), g0 * u, &b).accel_m_s2;
      sb += std::pow(a.norm() / g0 - 1.0, 2);
      sa += std::pow((a - b.accel_m_s2).norm() / g0 - 1.0, 2);
    }
    sum_before += sb / poses;
    sum_after += sa / poses;
  }
  const double before = std::sqrt(sum_before / runs), after = std::sqrt(sum_after / runs);
  INFO("before " << before << " g0 (predicted " << before_pred << ", paper 0.0695); after " << after
                 << " g0 (predicted " << after_pred << ", paper 0.0091)");
  CHECK(before == Approx(before_pred).epsilon(0.10));
  CHECK(after == Approx(after_pred).epsilon(0.10));
  CHECK(before == Approx(0.0695).epsilon(0.10));
  CHECK(after == Approx(0.0091).epsilon(0.10));
}

TEST_CASE("IMU model: reset replays, params are validated with their values", "[imu]") {
  const AxisRotationScene scene;
  const TruthTrajectory traj = make_axis_rotation(scene, sine_profile(0.1, 2.0), 1.0);
  ImuModel imu(ImuParams{}, ImuId::I2, Rng::for_stream(1, 2, "imu2"));
  const auto a = imu.simulate(traj);
  const auto b = imu.simulate(traj);
  REQUIRE(a.size() == b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    REQUIRE(a[i].gyro_rad_s == b[i].gyro_rad_s);
    REQUIRE(a[i].accel_m_s2 == b[i].accel_m_s2);
  }
  ImuParams p;
  p.gyroscope_noise_density = -1.0;
  CHECK_THROWS_WITH(ImuModel(p, ImuId::I2, Rng(1)), Catch::Contains("gyroscope_noise_density") && Catch::Contains("-1"));
  p = ImuParams{};
  p.rate_hz = 0.0;
  CHECK_THROWS_WITH(ImuModel(p, ImuId::I2, Rng(1)), Catch::Contains("rate_hz"));
  p = ImuParams{};
  p.accel.misalignment(1, 1) = 0.01;
  CHECK_THROWS_WITH(ImuModel(p, ImuId::I2, Rng(1)), Catch::Contains("accel.misalignment"));
  p = ImuParams{};
  p.gyro.bias_change.ramp_start_s = 5.0;
  p.gyro.bias_change.ramp_end_s = 1.0;
  CHECK_THROWS_WITH(ImuModel(p, ImuId::I2, Rng(1)), Catch::Contains("ramp_end_s"));
}
