#include <catch2/catch.hpp>

#include <cmath>

#include "fusion/filters/gyro_filter.hpp"
#include "synthetic_stream.hpp"

using namespace otsimu;
using namespace otsimu::testing;

namespace {
double rel_s(const SyntheticOptions& o, TimeNs t) { return ns_to_s(t - o.t0_ns); }
bool at_time(const SyntheticOptions& o, TimeNs t, double t_s) { return std::abs(rel_s(o, t) - t_s) < 1e-6; }
}  // namespace

TEST_CASE("gyro filter follows the OTS while visible", "[filters][gyro]") {
  SyntheticOptions o;
  o.duration_s = 3.0;
  const FilterConfig cfg = matching_config(o);
  GyroFilter f(cfg, calibration_for(o));
  int frames = 0;
  generate(o, [&](const Event& e) {
    feed(f, e);
    if (e.is_imu) return;
    ++frames;
    CHECK(so3::angle_between(f.estimate().q_OM, e.ots.q_OM) < 1e-12);
    CHECK((f.estimate().cov_theta_O - ots_orientation_covariance(cfg.noise)).norm() < 1e-20);
    CHECK((f.estimate().p_OT_O - (e.ots.p_OM_O + e.ots.q_OM * Vec3(0, 0, 0.3))).norm() < 1e-12);
  });
  CHECK(frames == 61);
  CHECK(f.diagnostics().ots_accepted == 61);
}

TEST_CASE("gyro filter dead-reckons with the start-up bias, and its covariance grows as derived",
          "[filters][gyro][occlusion]") {
  // A still marker and a start-up bias 0.1 deg/s off per axis. Dead reckoning from the frame at
  // 1.95 s: dtheta_O(t) = -R_OI2 db t (+ gyro noise), so the error angle is |db| t, and
  //   P_theta(t) = R_ots + t^2 R_OI2 P_b R_OI2^T + sigma_g^2 t I   (no cross term after the reset),
  // with P_b = sigma_b0^2 I isotropic, so R_OI2 P_b R_OI2^T = P_b (plus the bias random walk).
  SyntheticOptions o;
  o.amplitude_deg = 0.0;
  o.duration_s = 12.0;
  o.occlusions = {{2.0, 13.0}};
  o.gyro_random_walk = 0.0;
  const Vec3 db = Vec3(0.1, -0.1, 0.1) * kRadPerDeg;
  FilterConfig cfg = matching_config(o);
  cfg.noise.gyroscope_random_walk = 1e-6;
  GyroFilter f(cfg, calibration_for(o, -db));  // truth = calibration + db
  generate(o, [&](const Event& e) {
    feed(f, e);
    if (!e.is_imu || e.imu.imu != ImuId::I2 || !at_time(o, e.imu.t_ns, 12.0)) return;
    const double t = 12.0 - 1.95;
    const FilterEstimate est = f.estimate();
    // Error: |db| t = 0.1 sqrt(3) * 10.05 = 1.74 deg, give or take the 0.21 deg start error and
    // the gyro's sigma_g sqrt(3 t) = 0.016 deg.
    const double err = orientation_error(e.q_OM_true, est.q_OM) * kDegPerRad;
    CHECK(err == Approx(0.1 * std::sqrt(3.0) * t).margin(0.4));
    const double sb2 = std::pow(cfg.initial_gyro_bias_sigma_rad_s, 2);
    const double qg = std::pow(cfg.noise.gyroscope_noise_density, 2);
    const double qb = std::pow(cfg.noise.gyroscope_random_walk, 2);
    // The bias random walk: P_b grew by qb 1.95 s before the reset, and inside the window
    // int int min(s, s') qb adds qb t^3 / 3.
    const Mat3 expected = ots_orientation_covariance(cfg.noise) +
                          (t * t * sb2 + qb * (1.95 * t * t + t * t * t / 3.0) + qg * t) * Mat3::Identity();
    CHECK((est.cov_theta_O - expected).norm() / expected.norm() < 2e-3);
    CHECK(est.cov_gyro_bias(0, 0) == Approx(sb2 + qb * 12.0).epsilon(1e-9));
  });
  CHECK(f.diagnostics().ots_occluded == 201);  // frames at 2.00 .. 12.00 s
}

TEST_CASE("gyro filter integrates from the OTS frame's own time, not from the IMU sample before it",
          "[filters][gyro]") {
  // A constant turn of 1 rad/s about z, IMU2 at 100 Hz, exact. A frame exposed between two IMU
  // samples (at 15 ms) must be carried forward only over the 5 ms to the next sample, and a
  // frame that arrives late (exposed at 15 ms, delivered after the 20 ms sample) over the 5 ms it
  // is old. Before the fix the first overshot by the rate x 5 ms (0.29 deg).
  FilterConfig cfg;
  FusionCalibration cal;
  const Vec3 w(0, 0, 1.0);
  const auto truth = [&](double t) { return so3::exp_quat(w * t); };
  const auto imu = [&](double t) {
    ImuSample s;
    s.t_ns = s_to_ns(t);
    s.imu = ImuId::I2;
    s.gyro_rad_s = w;
    s.accel_m_s2 = Vec3(0, 0, kStandardGravity);
    return s;
  };
  const auto frame = [&](double t) {
    OtsSample o;
    o.t_ns = o.arrival_ns = s_to_ns(t);
    o.visible = true;
    o.spheres_seen = 4;
    o.q_OM = truth(t);
    return o;
  };
  {
    GyroFilter f(cfg, cal);
    f.predict(imu(0.0));
    f.predict(imu(0.01));
    f.update(frame(0.015));
    f.predict(imu(0.02));
    CHECK(so3::angle_between(f.estimate().q_OM, truth(0.02)) < 1e-9);
    f.predict(imu(0.03));
    CHECK(so3::angle_between(f.estimate().q_OM, truth(0.03)) < 1e-9);
  }
  {
    GyroFilter f(cfg, cal);
    f.predict(imu(0.0));
    f.predict(imu(0.01));
    f.predict(imu(0.02));
    f.update(frame(0.015));  // late
    CHECK(so3::angle_between(f.estimate().q_OM, truth(0.02)) < 1e-9);
    f.predict(imu(0.03));
    CHECK(so3::angle_between(f.estimate().q_OM, truth(0.03)) < 1e-9);
  }
}
