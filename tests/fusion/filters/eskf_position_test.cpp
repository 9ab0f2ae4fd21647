// The position eskf with the trocar constraint (fusion/filters/eskf_position.hpp): the
// constraint's Jacobian against finite differences, no heap allocation per step, the port set
// from the online least squares at the first hidden frame, and the depth and lateral behaviour on
// a synthetic still instrument. The NEES on a simulated MIS run is in tests/bench/trocar_test.cpp.
#include <catch2/catch.hpp>

#include <cmath>

#include "fusion/filters/eskf_position.hpp"
#include "fusion/so3.hpp"
#include "tests/support/counting_allocator.hpp"

using namespace otsimu;

namespace {

FusionCalibration calibration() {
  FusionCalibration c;
  c.q_MI2 = Quat(so3::exp(Vec3(0.3, -0.2, 0.5)));
  c.q_OI1 = Quat::Identity();
  c.p_MT_M = Vec3(0, 0, -0.3);
  return c;
}

EskfPositionOptions options() {
  EskfPositionOptions o;
  o.p_MI2_M = Vec3(-0.02, 0.006, 0.03);
  return o;
}

// The state's error injection, as the filter applies it: q = Exp(dtheta) q, p += dp, c += dc and
// the breathing's amplitudes a_s += da_s, a_c += da_c (the port c + a_s sin + a_c cos at a phase).
constexpr double kSin = 0.6, kCos = -0.8;
const Vec3 kAs(1e-3, -2e-3, 0.5e-3), kAc(-1e-3, 0.5e-3, 2e-3);
EskfPositionFilter::Constraint perturbed(const EskfPositionFilter& f, const Quat& q, const Vec3& p, const Vec3& c,
                                         int i, double eps) {
  Vec3 dth = Vec3::Zero(), dp = Vec3::Zero(), dc = Vec3::Zero(), das = Vec3::Zero(), dac = Vec3::Zero();
  if (i < 3) dth[i] = eps;
  else if (i >= 6 && i < 9) dp[i - 6] = eps;
  else if (i >= 15 && i < 18) dc[i - 15] = eps;
  else if (i >= 36 && i < 39) das[i - 36] = eps;
  else if (i >= 39 && i < 42) dac[i - 39] = eps;
  return f.constraint_model(so3::exp_quat(dth) * q, p + dp, c + dc, kAs + das, kAc + dac, kSin, kCos);
}

}  // namespace

TEST_CASE("eskf_position constraint Jacobian matches finite differences", "[filters][eskf_position]") {
  const EskfPositionFilter f(FilterConfig{}, options(), calibration());
  const Quat q(so3::exp(Vec3(0.4, -1.1, 0.7)));
  const Vec3 p(0.02, -0.1, 0.95);
  // A port near the shaft line (the filter's working point) and one far from it.
  for (const Vec3& c : {Vec3(0.01, 0.12, 1.01), Vec3(0.2, 0.3, 0.7)}) {
    const EskfPositionFilter::Constraint k = f.constraint_model(q, p, c, kAs, kAc, kSin, kCos);
    const EskfPositionFilter::Constraint fixed = f.constraint_model(q, p, c + kSin * kAs + kCos * kAc);
    CHECK((k.h - fixed.h).norm() < 1e-15);
    CHECK(k.H.leftCols<36>() == fixed.H.leftCols<36>());
    CHECK(fixed.H.middleCols<6>(36).isZero());  // the breathing's amplitudes
    CHECK(fixed.H.rightCols<3>().isZero());     // gravity: not in the constraint
    const double eps = 1e-6;
    for (int i = 0; i < EskfPositionFilter::kDim; ++i) {
      const Eigen::Vector2d num =
          (perturbed(f, q, p, c, i, eps).h - perturbed(f, q, p, c, i, -eps).h) / (2.0 * eps);
      INFO("column " << i);
      CHECK((num - k.H.col(i)).norm() < 1e-7);
    }
  }
}

TEST_CASE("eskf_position constraint is zero when the port lies on the shaft line", "[filters][eskf_position]") {
  const EskfPositionFilter f(FilterConfig{}, options(), calibration());
  const Quat q(so3::exp(Vec3(0.2, 0.5, -0.3)));
  const Vec3 p_M(0.0, 0.0, 1.0);
  const Vec3 p = p_M + q * options().p_MI2_M;
  // The port 0.12 m from the marker along the shaft (-z_M), and off it by 2 mm along x_M.
  const Vec3 on = p_M + q * Vec3(0, 0, -0.12);
  CHECK(f.constraint_model(q, p, on).h.norm() < 1e-12);
  const Vec3 off = on + q * Vec3(0.002, 0, 0);
  CHECK(std::abs(f.constraint_model(q, p, off).h.norm() - 0.002) < 1e-12);
}

namespace {

// A still instrument, shaft through a port at 0.1 m: IMU readings of gravity only (+y_O down).
struct StillRig {
  Quat q_OM = Quat(so3::exp(Vec3(0.1, 0.05, 0.02)));
  Vec3 p_OM = Vec3(0.0, 0.0, 1.0);
  Vec3 port() const { return p_OM + q_OM * Vec3(0, 0, -0.1); }
  ImuSample imu2(TimeNs t, const FusionCalibration& c) const {
    ImuSample s;
    s.t_ns = t;
    s.imu = ImuId::I2;
    const Quat q_OI2 = q_OM * c.q_MI2;
    s.accel_m_s2 = q_OI2.conjugate() * Vec3(0, -kStandardGravity, 0);
    return s;
  }
  ImuSample imu1(TimeNs t) const {
    ImuSample s;
    s.t_ns = t;
    s.imu = ImuId::I1;
    s.accel_m_s2 = Vec3(0, -kStandardGravity, 0);
    return s;
  }
  OtsSample ots(TimeNs t, bool visible, double yaw) const {
    OtsSample o;
    o.t_ns = o.arrival_ns = t;
    o.visible = visible;
    o.spheres_seen = visible ? 4 : 0;
    // Lines through the port in several directions (the instrument pivoted) for the least squares.
    const Quat q = Quat(so3::exp(Vec3(yaw, 0, 0))) * q_OM;
    o.q_OM = q;
    o.p_OM_O = port() - q * Vec3(0, 0, -0.1);
    return o;
  }
};

constexpr TimeNs kStep = 10'000'000;

// Visible for 2 s: the frames pivot about the port by +-0.2 rad (only the last pose is the still one).
void show_pivoting(EskfPositionFilter& f, const StillRig& rig) {
  for (int k = 0; k <= 200; ++k) {
    const TimeNs t = k * kStep;
    f.predict(rig.imu1(t));
    if (k % 5 == 0) f.update(rig.ots(t, true, k < 200 ? 0.2 * std::sin(0.1 * k) : 0.0));
  }
}

// Hidden for 5 s, IMU2 only, the instrument still at its last pose; `at_step` after each step. The
// heap allocations counted over it.
template <class AtStep>
std::int64_t hide_still(EskfPositionFilter& f, const StillRig& rig, const FusionCalibration& cal, AtStep at_step) {
  testing::AllocationCounter counter;
  for (int k = 201; k <= 700; ++k) {
    const TimeNs t = k * kStep;
    f.predict(rig.imu1(t));
    f.predict(rig.imu2(t, cal));
    if (k % 5 == 0) f.update(rig.ots(t, false, 0.0));
    at_step(k);
    (void)f.estimate();
    (void)f.position_estimate();
  }
  return counter.stop();
}

}  // namespace

TEST_CASE("eskf_position sets the port at the first hidden frame and allocates nothing per step",
          "[filters][eskf_position][allocation]") {
  const FusionCalibration cal = calibration();
  EskfPositionOptions o = options();
  EskfPositionFilter f(FilterConfig{}, o, cal);
  const StillRig rig;
  show_pivoting(f, rig);
  CHECK(f.port_estimate().ok());
  CHECK((f.port_estimate().port() - rig.port()).norm() < 1e-9);
  CHECK_FALSE(f.position_estimate().port_set);
  CHECK(hide_still(f, rig, cal, [](int) {}) == 0);
  const PositionEstimate pe = f.position_estimate();
  CHECK(pe.port_set);
  CHECK(pe.constraint_updates > 400);
  CHECK((pe.port_O - rig.port()).norm() < 1e-4);
  CHECK(f.diagnostics().healthy);
}

TEST_CASE("eskf_position follows a fitted breathing port from the first hidden frame without allocating",
          "[filters][eskf_position][allocation]") {
  const FusionCalibration cal = calibration();
  EskfPositionOptions o = options();
  o.constraint.port_motion_sigma_m = 2e-3;    // the Gauss-Markov fallback: not used once the sine is fitted
  o.constraint.port_motion_period_s = 1.3;
  EskfPositionFilter f(FilterConfig{}, o, cal);
  const StillRig rig;  // a fixed port: the fitted sine has no amplitude
  show_pivoting(f, rig);
  REQUIRE(f.periodic_port_estimate().ok());
  const auto at_first_hidden = [&](int k) {
    if (k != 205) return;
    // Set at the first hidden frame from the fit, at the filter's time, with its covariance (the
    // residual motion 0).
    const PositionEstimate pe = f.position_estimate();
    const double ts = ns_to_s(f.estimate().t_ns);
    CHECK(pe.port_periodic);
    CHECK((pe.port_O - f.periodic_port_estimate().port(ts)).norm() < 1e-12);
    CHECK((pe.cov_port - f.periodic_port_estimate().covariance(ts)).norm() < 1e-12 * pe.cov_port.norm());
  };
  CHECK(hide_still(f, rig, cal, at_first_hidden) == 0);
  PositionEstimate pe = f.position_estimate();
  CHECK(pe.port_periodic);
  // 2 s of lines pivoting by +-0.2 rad about one axis know the sine's amplitudes less well than a
  // fixed port: the port within its covariance (the 99.9 % point of chi-square(3)) and 1 mm.
  const Vec3 e = pe.port_O - rig.port();
  INFO("port error " << e.transpose() << " m, sigma " << pe.cov_port.diagonal().cwiseSqrt().transpose());
  CHECK(e.dot(pe.cov_port.ldlt().solve(e)) < 16.27);
  CHECK(e.norm() < 1e-3);
  CHECK(f.diagnostics().healthy);
  // A port set from outside (an offline pivot fit) is a fixed one: the sine's state is dropped.
  f.set_port(rig.port(), Mat3::Identity() * 1e-8);
  pe = f.position_estimate();
  CHECK_FALSE(pe.port_periodic);
  CHECK((pe.port_O - rig.port()).norm() < 1e-15);
  CHECK(pe.cov_port.isApprox(Mat3::Identity() * (1e-8 + 4e-6), 1e-12));
}
