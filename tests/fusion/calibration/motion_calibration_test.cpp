// Calibration from visible motion on synthetic streams of known offset, mounting, gyro scale /
// non-orthogonality and OTS noise (fusion/calibration/motion_calibration.hpp).
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "fusion/calibration/motion_calibration.hpp"
#include "fusion/so3.hpp"

using namespace otsimu;

namespace {

struct Rig {
  double offset_s = 0.006;                 // IMU stamps = OTS stamps + offset
  Quat q_MI2 = Quat::Identity();
  Mat3 K = Mat3::Identity();               // omega_meas = K omega_I2 + b
  Vec3 bias = Vec3(0.01, -0.02, 0.005);    // [rad/s]
  double gyro_density = 1e-4;              // [rad/s/sqrt(Hz)]
  double ots_sigma = 0.02 * kRadPerDeg;    // per axis at rest
  double ots_per_rad_s = 0.0;              // growth with speed [s]
  double imu_rate = 200.0, ots_rate = 20.0, duration_s = 120.0;
  double amplitude = 1.0;                  // rad/s per axis
};

// Body rate of the marker: three incommensurate sines per axis.
Vec3 omega_M(double t, double a) {
  return a * Vec3(std::sin(0.9 * t) + 0.5 * std::sin(2.3 * t + 1), std::sin(1.3 * t + 2) + 0.4 * std::sin(3.1 * t),
                  std::sin(0.7 * t + 0.5) + 0.6 * std::sin(1.9 * t + 2.5));
}

struct Streams {
  std::vector<TimeNs> imu_t;
  std::vector<Vec3> imu_w;
  std::vector<OtsSample> ots;
};

Streams make(const Rig& rig, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  // The truth on a fine grid (10 kHz), R_OM(t).
  const double h = 1e-4;
  const auto steps = static_cast<std::size_t>(rig.duration_s / h) + 1;
  std::vector<Quat> q(steps);
  q[0] = Quat::Identity();
  for (std::size_t i = 1; i < steps; ++i) {
    const double tm = (static_cast<double>(i) - 0.5) * h;
    q[i] = (q[i - 1] * so3::exp_quat(omega_M(tm, rig.amplitude) * h)).normalized();
  }
  const auto truth_at = [&](double t) {
    const double x = t / h;
    const auto i = static_cast<std::size_t>(std::clamp(std::floor(x), 0.0, static_cast<double>(steps - 2)));
    return q[i].slerp(x - static_cast<double>(i), q[i + 1]);
  };
  Streams s;
  const Mat3 R_MI2 = rig.q_MI2.toRotationMatrix();
  // IMU: the sample stamped tau + offset averages the body rate over (tau - dt, tau].
  const double dt = 1.0 / rig.imu_rate;
  for (double tau = 1.0; tau < rig.duration_s - 1.0; tau += dt) {
    const Vec3 w_M = so3::log(truth_at(tau - dt).conjugate() * truth_at(tau)) / dt;
    Vec3 w = rig.K * (R_MI2.transpose() * w_M) + rig.bias;
    for (int k = 0; k < 3; ++k) w(k) += rig.gyro_density / std::sqrt(dt) * n01(rng);
    s.imu_t.push_back(s_to_ns(tau + rig.offset_s));
    s.imu_w.push_back(w);
  }
  for (double t = 2.0; t < rig.duration_s - 2.0; t += 1.0 / rig.ots_rate) {
    OtsSample o;
    o.t_ns = o.arrival_ns = s_to_ns(t);
    o.visible = true;
    const double sigma = std::sqrt(rig.ots_sigma * rig.ots_sigma +
                                   std::pow(rig.ots_per_rad_s * omega_M(t, rig.amplitude).norm(), 2));
    const Vec3 n(sigma * n01(rng), sigma * n01(rng), sigma * n01(rng));
    o.q_OM = (so3::exp_quat(n) * truth_at(t)).normalized();
    s.ots.push_back(o);
  }
  return s;
}

}  // namespace

TEST_CASE("motion calibration recovers a known time offset, mounting and gyro intrinsics", "[calibration]") {
  Rig rig;
  rig.q_MI2 = so3::exp_quat(Vec3(0.3, -0.2, 0.4) * kRadPerDeg);  // 0.54 deg
  // Not symmetric: K^-1's rotation part (0.1 deg about z) belongs to the mounting R, not to U.
  rig.K << 1.004, 0.004, -0.001,  //
      0.0005, 0.997, 0.003,       //
      -0.001, 0.003, 1.006;
  const Streams s = make(rig, 7);
  const calib::GyroIntegral gyro(s.imu_t, s.imu_w);
  const auto inc = calib::orientation_increments(s.ots, s_to_ns(0.075));
  REQUIRE(inc.size() > 2000);

  const calib::TimeOffsetEstimate off = calib::estimate_time_offset(gyro, inc);
  CHECK(std::abs(off.offset_s - rig.offset_s) < 1e-3);
  CHECK(std::abs(off.offset_s - rig.offset_s) < 4 * off.sigma_s + 1e-4);
  CHECK(off.sigma_s < 1e-3);
  CHECK_FALSE(off.at_search_limit);

  const calib::GyroMapEstimate map = calib::estimate_gyro_map(gyro, inc, off.offset_s);
  REQUIRE(map.observable);
  // U = K^-1 up to what a rotation absorbs: U K is a rotation near identity, so compare the
  // symmetric part of K^-1 with U.
  // omega_M = R_MI2 K^-1 (w - b): its polar factors are the estimate's, R_MI2 R_K and U_K.
  Mat3 R_K, U_K;
  calib::polar_decomposition(rig.K.inverse(), R_K, U_K);
  CHECK((map.U - U_K).cwiseAbs().maxCoeff() < 1.5e-3);
  CHECK(so3::angle_between(map.q_MI2, Quat(rig.q_MI2.toRotationMatrix() * R_K)) * kDegPerRad < 0.1);
  CHECK((map.bias - rig.bias).norm() < 2e-3);
  CHECK(map.rotation_sigma_rad.maxCoeff() * kDegPerRad < 0.05);
}

TEST_CASE("motion calibration finds a negative offset and no misalignment when there is none", "[calibration]") {
  Rig rig;
  rig.offset_s = -0.0123;
  const Streams s = make(rig, 11);
  const calib::GyroIntegral gyro(s.imu_t, s.imu_w);
  const auto inc = calib::orientation_increments(s.ots, s_to_ns(0.075));
  const calib::TimeOffsetEstimate off = calib::estimate_time_offset(gyro, inc);
  CHECK(std::abs(off.offset_s - rig.offset_s) < 1e-3);
  const calib::GyroMapEstimate map = calib::estimate_gyro_map(gyro, inc, off.offset_s);
  CHECK(so3::angle_between(map.q_MI2, Quat::Identity()) * kDegPerRad < 0.1);
  CHECK(map.scale_error().cwiseAbs().maxCoeff() < 2e-3);
}

TEST_CASE("motion calibration measures the OTS noise in motion and its growth with speed", "[calibration]") {
  Rig rig;
  rig.ots_sigma = 0.03 * kRadPerDeg;
  rig.ots_per_rad_s = 0.05 * kRadPerDeg;  // 0.05 deg per rad/s
  rig.duration_s = 200;
  const Streams s = make(rig, 3);
  const calib::GyroIntegral gyro(s.imu_t, s.imu_w);
  const auto inc = calib::orientation_increments(s.ots, s_to_ns(0.075));
  const calib::TimeOffsetEstimate off = calib::estimate_time_offset(gyro, inc);
  const calib::GyroMapEstimate map = calib::estimate_gyro_map(gyro, inc, off.offset_s);
  const calib::OtsNoiseEstimate n =
      calib::estimate_ots_noise(gyro, inc, off.offset_s, map.G, map.bias, rig.gyro_density);
  CHECK(n.speed_dependent);
  CHECK(n.sigma0_rad == Approx(rig.ots_sigma).epsilon(0.2));
  CHECK(n.slope_s == Approx(rig.ots_per_rad_s).epsilon(0.2));
  REQUIRE(n.bins.size() == 8);
  CHECK(n.bins.back().sigma_rad > n.bins.front().sigma_rad);
}

TEST_CASE("motion calibration separates a noisy gyro's share of the residual from the OTS's", "[calibration]") {
  // A gyro 20x noisier than the rest of these rigs (as BROAD's in motion): the residual's growth
  // with the interval is the gyro's, what is left at zero length the OTS's.
  Rig rig;
  rig.gyro_density = 2e-3;  // [rad/s/sqrt(Hz)]
  rig.ots_sigma = 0.03 * kRadPerDeg;
  rig.duration_s = 200;
  const Streams s = make(rig, 9);
  const calib::GyroIntegral gyro(s.imu_t, s.imu_w);
  const auto inc = calib::orientation_increments(s.ots, s_to_ns(0.075));
  const calib::GyroMapEstimate map = calib::estimate_gyro_map(gyro, inc, rig.offset_s);
  const calib::OtsNoiseEstimate n = calib::estimate_ots_noise(gyro, inc, rig.offset_s, map.G, map.bias, 0.0);
  CHECK(n.gyro_noise_density == Approx(rig.gyro_density).epsilon(0.2));
  CHECK(n.sigma0_rad == Approx(rig.ots_sigma).epsilon(0.2));
}

TEST_CASE("motion calibration says a still or translating marker does not observe the gyro map", "[calibration]") {
  Rig rig;
  rig.amplitude = 0.01;  // 0.6 deg/s: nothing to fit the map to
  const Streams s = make(rig, 5);
  const calib::GyroIntegral gyro(s.imu_t, s.imu_w);
  const auto inc = calib::orientation_increments(s.ots, s_to_ns(0.075));
  const calib::GyroMapEstimate map = calib::estimate_gyro_map(gyro, inc, 0.0);
  CHECK_FALSE(map.observable);
}

TEST_CASE("gyro integral follows the filters' convention: a sample's rate holds over the interval ending at its stamp",
          "[calibration]") {
  const calib::GyroIntegral g({0, 10, 20}, {Vec3::Zero(), Vec3(1, 0, 0), Vec3(0, 2, 0)});
  Vec3 out;
  REQUIRE(g.integral(5, 15, out));
  CHECK(out.x() == Approx(5e-9));
  CHECK(out.y() == Approx(10e-9));
  CHECK_FALSE(g.integral(-1, 5, out));
  Quat q;
  REQUIRE(g.rotation(0, 20, Mat3::Identity(), Vec3::Zero(), q));
  CHECK(so3::log(q).norm() == Approx(std::sqrt(1e-16 + 4e-16)).epsilon(1e-6));
}

TEST_CASE("polar decomposition splits a map into a rotation and a symmetric part", "[calibration]") {
  const Mat3 R = so3::exp(Vec3(0.1, -0.3, 0.2));
  Mat3 S;
  S << 1.01, 0.003, 0.0, 0.003, 0.99, -0.002, 0.0, -0.002, 1.0;
  Mat3 Rh, Uh;
  calib::polar_decomposition(R * S, Rh, Uh);
  CHECK((Rh - R).cwiseAbs().maxCoeff() < 1e-12);
  CHECK((Uh - S).cwiseAbs().maxCoeff() < 1e-12);
}
