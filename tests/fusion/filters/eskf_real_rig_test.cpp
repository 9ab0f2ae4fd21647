// The eskf's options for a real rig (fusion/filters/config.hpp, noise.hpp): robust OTS updates,
// adaptive OTS noise, OTS noise growing with speed and gyro noise growing with the rate.
#include <catch2/catch.hpp>

#include <cmath>

#include "fusion/filters/eskf.hpp"
#include "synthetic_stream.hpp"

using namespace otsimu;
using namespace otsimu::testing;

namespace {

// Mean NIS of the OTS updates over a stream.
double mean_nis(EskfFilter& f, const SyntheticOptions& o, double from_s = 5.0) {
  double s = 0;
  int n = 0;
  generate(o, [&](const Event& e) {
    feed(f, e);
    if (!e.is_imu && f.diagnostics().last_update_accepted && ns_to_s(e.ots.t_ns - o.t0_ns) > from_s) {
      s += f.diagnostics().last_nis;
      ++n;
    }
  });
  return s / n;
}

}  // namespace

TEST_CASE("eskf robust OTS update bounds how far an outlier below the gate moves the estimate", "[filters][eskf]") {
  // The same stream with and without one 0.5 deg outlier frame (4 sigma, inside the gate): how far
  // it pulls each filter's estimate.
  SyntheticOptions clean;
  clean.duration_s = 10.1;
  SyntheticOptions dirty = clean;
  dirty.outliers.push_back({10.0, Vec3(0.0, 0.0, 0.5 * kRadPerDeg)});
  const auto pull = [&](double robust_probability) {
    FilterConfig c = matching_config(clean);
    c.eskf.robust_probability = robust_probability;
    EskfFilter a(c, calibration_for(clean)), b(c, calibration_for(dirty));
    generate(clean, [&](const Event& e) { feed(a, e); });
    generate(dirty, [&](const Event& e) { feed(b, e); });
    CHECK(b.diagnostics().ots_gated == 0);
    return so3::angle_between(a.estimate().q_OM, b.estimate().q_OM);
  };
  const double plain = pull(0.0), robust = pull(0.9);
  CHECK(plain > 0.0);
  CHECK(robust < 0.6 * plain);
}

TEST_CASE("eskf adaptive OTS noise finds the tracker's noise when it was configured 10x too small", "[filters][eskf]") {
  SyntheticOptions o;
  o.duration_s = 40.0;
  FilterConfig wrong = matching_config(o);
  wrong.noise.ots_orientation_sigma_rad = o.ots_sigma_rad / 10.0;
  wrong.eskf.gate_probability = 1.0;  // keep every frame, so both see the same data
  FilterConfig adaptive = wrong;
  adaptive.eskf.adaptive_ots_noise = true;
  EskfFilter a(wrong, calibration_for(o)), b(adaptive, calibration_for(o));
  const double nis_wrong = mean_nis(a, o, 20.0), nis_adaptive = mean_nis(b, o, 20.0);
  CHECK(nis_wrong > 20.0);  // 3 dof: 3 when the noise is right
  CHECK(nis_adaptive == Approx(3.0).epsilon(0.3));
}

TEST_CASE("eskf gyro noise growing with the rate widens the prediction as derived", "[filters][eskf]") {
  FilterConfig c;
  c.noise.gyroscope_noise_density = 1e-4;
  c.noise.gyroscope_random_walk = 0.0;
  FilterConfig k = c;
  k.noise.gyroscope_noise_per_rad_s = 2e-3;  // kappa [sqrt(s)]
  FusionCalibration cal;
  EskfFilter a(c, cal), b(k, cal);
  OtsSample first;
  first.t_ns = first.arrival_ns = 0;
  first.visible = true;
  first.spheres_seen = 4;
  ImuSample x;
  x.imu = ImuId::I2;
  x.gyro_rad_s = Vec3(0, 0, 2.0);  // 2 rad/s
  x.accel_m_s2 = Vec3(0, 0, kStandardGravity);
  a.predict(x);
  b.predict(x);
  a.update(first);
  b.update(first);
  for (int i = 1; i <= 100; ++i) {
    x.t_ns = s_to_ns(i * 0.01);
    a.predict(x);
    b.predict(x);
  }
  // Over 1 s the orientation variance grows by (sigma_g^2 + kappa^2 |omega|^2) per second, per axis
  // (plus the bias prior's share, the same in both).
  const double extra = (b.estimate().cov_theta_O - a.estimate().cov_theta_O).trace() / 3.0;
  CHECK(extra == Approx(2e-3 * 2e-3 * 4.0).epsilon(0.02));
}

TEST_CASE("eskf OTS noise growing with speed makes fast frames count less", "[filters][eskf]") {
  SyntheticOptions o;
  o.duration_s = 12.0;
  o.amplitude_deg = 40.0;
  o.period_s = 2.0;  // up to 2.2 rad/s
  FilterConfig c = matching_config(o);
  FilterConfig k = c;
  k.noise.ots_orientation_sigma_per_rad_s = 0.2 * kRadPerDeg;
  EskfFilter a(c, calibration_for(o)), b(k, calibration_for(o));
  // The same frames, each weighed less in b: its NIS is smaller and its covariance larger.
  CHECK(mean_nis(b, o) < 0.8 * mean_nis(a, o));
  CHECK(b.estimate().cov_theta_O.trace() > a.estimate().cov_theta_O.trace());
}

TEST_CASE("eskf mounting-error states learn a misalignment the calibration missed", "[filters][eskf]") {
  // The filter is told R_MI2 off by 0.5 deg about an axis across the turn (the turn's own axis is
  // unobservable: a rotation about the rate leaves the rate alone). With the states it learns it.
  SyntheticOptions o;
  o.duration_s = 40.0;
  o.amplitude_deg = 30.0;
  o.period_s = 3.0;
  const Vec3 axis_M = o.q_MI2 * rate_axis_I2(o);
  const Vec3 across = axis_M.unitOrthogonal();
  FusionCalibration told = calibration_for(o);
  told.q_MI2 = (so3::exp_quat(across * 0.5 * kRadPerDeg) * o.q_MI2).normalized();
  FilterConfig c = matching_config(o);
  c.eskf.estimate_gyro_scale = true;
  c.eskf.initial_gyro_scale_sigma = 1e-3;
  c.eskf.estimate_gyro_misalignment = true;
  EskfIntrinsicsFilter f(c, told);
  generate(o, [&](const Event& e) { feed(f, e); });
  // The filter turns rates by R_told Exp(m): the truth is R_told Exp(m) = R_true, so
  // m = R_told^T R_true's rotation vector, seen across the axis.
  const Vec3 m_true = so3::log(told.q_MI2.conjugate() * o.q_MI2);
  const Vec3 across_I2 = o.q_MI2.conjugate() * across;
  CHECK(std::abs((f.gyro_misalignment() - m_true).dot(across_I2)) * kDegPerRad < 0.1);
  CHECK(f.diagnostics().numerical_repairs == 0);
}
