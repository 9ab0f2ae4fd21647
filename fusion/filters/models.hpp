#pragma once
// Process and measurement models of the filters, with their Jacobians. Header-only and
// allocation-free; each Jacobian is checked against finite differences in
// tests/fusion/filters/jacobian_test.cpp.
//
// Error conventions (fusion/filter.hpp): R_OM_true = Exp(dtheta_O) R_OM_est (O frame);
// b_true = b_est + db (I2 axes); s_true = s_est + ds (gyro scale-factor error, I2 axes).
#include <cmath>

#include "fusion/so3.hpp"
#include "fusion/types.hpp"

namespace otsimu::models {

// IMU2's gyro, to first order in the scale error s: gyro = (I + diag(s)) omega + b + n. The filters
// invert it as omega_hat = (I - diag(s)) (gyro - b).
inline Vec3 corrected_rate_I2(const Vec3& gyro, const Vec3& bias, const Vec3& scale) {
  return (gyro - bias).cwiseProduct(Vec3::Ones() - scale);
}
// J_omega_bias: d omega_true / d db = -(I - diag(s)).
inline Mat3 J_omega_bias(const Vec3& scale) { return -(Vec3::Ones() - scale).asDiagonal().toDenseMatrix(); }
// J_omega_scale: d omega_true / d ds = -diag(gyro - b).
inline Mat3 J_omega_scale(const Vec3& gyro, const Vec3& bias) { return -(gyro - bias).asDiagonal().toDenseMatrix(); }

// The marker turning at a constant body rate omega_I2 for dt, the OTS still:
// R_OM(t + dt) = R_OM(t) Exp(R_MI2 omega_I2 dt). A is the O-frame error's sensitivity to a rate
// error: dtheta_O(t + dt) = dtheta_O(t) + A domega_I2, with A = R_OM(t + dt) Jr(phi) R_MI2 dt, because
// R Exp(phi + d) = R Exp(phi) Exp(Jr(phi) d) = Exp(R' Jr(phi) d) R' with R' = R Exp(phi), d = R_MI2 domega dt.
struct RotationStep {
  Quat q_OM;
  Mat3 A;  // J_theta_omegaI2 [s]
};
// Taylor series in t = th^2 to degree 4 (Horner), for th < 0.1 rad: the first omitted terms are
// below 3e-19 relative, so each is within a rounding of the exact value (exp_and_right_jacobian).
namespace series {
constexpr double kMaxTh2 = 1e-2;
inline double cos_half(double t) {  // cos(th/2)
  return 1.0 + t * (-1.0 / 8.0 + t * (1.0 / 384.0 + t * (-1.0 / 46080.0 + t * (1.0 / 10321920.0))));
}
inline double sin_half_over_th(double t) {  // sin(th/2)/th
  return 0.5 + t * (-1.0 / 48.0 + t * (1.0 / 3840.0 + t * (-1.0 / 645120.0 + t * (1.0 / 185794560.0))));
}
inline double one_minus_cos_over_th2(double t) {  // (1 - cos th)/th^2
  return 0.5 + t * (-1.0 / 24.0 + t * (1.0 / 720.0 + t * (-1.0 / 40320.0 + t * (1.0 / 3628800.0))));
}
inline double th_minus_sin_over_th3(double t) {  // (th - sin th)/th^3
  return 1.0 / 6.0 + t * (-1.0 / 120.0 + t * (1.0 / 5040.0 + t * (-1.0 / 362880.0 + t * (1.0 / 39916800.0))));
}
}  // namespace series

// Exp(phi) and Jr(phi) = I - (1 - cos th)/th^2 W + (th - sin th)/th^3 W^2 (W = hat(phi)) from one
// sincos of th/2 (1 - cos th = 2 s^2, sin th = 2 s c); Taylor series below th = 1e-5, exact there
// to 1e-20. The same values as so3::exp_quat and so3::right_jacobian, in one pass.
// long_series: below th = 0.1 rad (10 rad/s over a 100 Hz sample: nearly every IMU step) the four
// coefficients come from their Taylor series (namespace series) instead: no sqrt, sincos or
// division on the step's critical path (the sincos call alone was ~100 instructions), and no
// cancellation in th - sin th (the sincos form loses up to 1e-3 of (th - sin th)/th^3 near
// th = 1e-5); jacobian_test.cpp checks every branch. rotate_by_body_rate (eskf and gyro steps) uses
// it; the paper filter's bias least squares (advance_bias_sensitivity) keeps the short series,
// because it amplifies a one-rounding change to ~1e-11 in its figures and it is not on the step
// budget.
inline void exp_and_right_jacobian(const Vec3& phi, Quat& dq, Mat3& Jr, bool long_series = false) {
  const double th2 = phi.squaredNorm();
  double c, s_over_th, a, b;
  if (long_series && th2 < series::kMaxTh2) {
    c = series::cos_half(th2);
    s_over_th = series::sin_half_over_th(th2);
    a = series::one_minus_cos_over_th2(th2);
    b = series::th_minus_sin_over_th3(th2);
  } else if (th2 < 1e-10) {
    c = 1.0 - th2 / 8.0;
    s_over_th = 0.5 - th2 / 48.0;
    a = 0.5 - th2 / 24.0;
    b = 1.0 / 6.0 - th2 / 120.0;
  } else {
    const double th = std::sqrt(th2);
    const double s = std::sin(0.5 * th);
    c = std::cos(0.5 * th);
    s_over_th = s / th;
    a = 2.0 * s * s / th2;
    b = (th - 2.0 * s * c) / (th2 * th);
  }
  dq = Quat(c, s_over_th * phi.x(), s_over_th * phi.y(), s_over_th * phi.z());
  // W^2 = phi phi^T - th^2 I.
  Jr = b * (phi * phi.transpose()) - a * so3::hat(phi);
  Jr.diagonal().array() += 1.0 - b * th2;
}

// so3::exp_quat with the long series below th = 0.1 rad (no sincos call, sqrt or division): the
// eskf's injection of an update's small dtheta. The sincos form beyond.
inline Quat exp_quat_small(const Vec3& phi) {
  const double th2 = phi.squaredNorm();
  if (!(th2 < series::kMaxTh2)) return so3::exp_quat(phi);
  const double s_over_th = series::sin_half_over_th(th2);
  return Quat(series::cos_half(th2), s_over_th * phi.x(), s_over_th * phi.y(), s_over_th * phi.z());
}

// A is taken from the step's start: R_OM(t + dt) Jr(phi) = R_OM(t) Exp(phi) Jr(phi) = R_OM(t) Jr(phi)^T
// (Exp(phi) Jr(phi) = Jl(phi) = Jr(phi)^T), so it does not wait for the new quaternion to be
// formed and normalised (the two chains run side by side; the same A to rounding).
inline RotationStep rotate_by_body_rate(const Quat& q_OM, const Mat3& R_MI2, const Vec3& omega_I2, double dt) {
  const Vec3 phi = R_MI2 * omega_I2 * dt;
  Quat dq;
  Mat3 Jr;
  exp_and_right_jacobian(phi, dq, Jr, /*long_series=*/true);
  RotationStep out;
  out.q_OM = (q_OM * dq).normalized();
  out.A = q_OM.toRotationMatrix() * (Jr.transpose() * (R_MI2 * dt));
  return out;
}

// Eq. (2) as a measurement of R_OM's tilt. The gravity direction seen by IMU1 (on the still OTS)
// is the measurement, the one seen by IMU2 carried through R_OM R_MI2 the prediction:
//   z = unit(R_OI1 (a_I1 - b1)),  h(R_OM) = unit(R_OM R_MI2 (a_I2 - b2)),  r = z - h.
// With R_OM_true = Exp(dtheta) R_OM: h(true) = Exp(dtheta) h = h - hat(h) dtheta, so
// H_theta = -hat(h). The component of r along h is second order: only the tilt is observed.
struct TiltPrediction {
  Vec3 z_O;       // measured gravity direction (specific-force direction, up) in O
  Vec3 h_O;       // predicted direction
  Mat3 H_theta;   // J_h_theta
};
inline TiltPrediction tilt_model(const Quat& q_OM, const Mat3& R_MI2, const Mat3& R_OI1, const Vec3& a_I1_corrected,
                                 const Vec3& a_I2_corrected) {
  TiltPrediction t;
  t.z_O = (R_OI1 * a_I1_corrected).normalized();
  t.h_O = (q_OM * (R_MI2 * a_I2_corrected)).normalized();
  t.H_theta = -so3::hat(t.h_O);
  return t;
}

// The paper's filter state is the ZYX Euler angles rpy of R_OM. E maps Euler-angle rates (and
// small Euler errors) to the fixed-frame (O) angular velocity (rotation vector):
// omega_O = E(rpy) d(rpy)/dt, dtheta_O = E(rpy) d(rpy); E = C_ref^-1 of Eq. (5).
// For R = Rz(yaw) Ry(pitch) Rx(roll): omega_O = roll' Rz Ry x + pitch' Rz y + yaw' z.
inline Mat3 euler_zyx_to_fixed_omega(const Vec3& rpy) {
  const double cy = std::cos(rpy.z()), sy = std::sin(rpy.z());
  const double cp = std::cos(rpy.y()), sp = std::sin(rpy.y());
  Mat3 E;
  E << cy * cp, -sy, 0,  //
      sy * cp, cy, 0,    //
      -sp, 0, 1;
  return E;
}

// Sensitivity of the gyro-integrated rotation to a bias error (section 2.2.2's least squares).
// R_gyro integrates omega_hat = gyro - b_base; the truth integrates omega_hat - db. With
// e_k = Log(R_gyro_k^T R_true_k) (M frame), to first order
//   e_{k+1} = Exp(phi_k)^T e_k - Jr(phi_k) R_MI2 dt db,   phi_k = R_MI2 omega_hat_k dt,
// so e_k = Phi_k e_0 + J_k db with Phi_{k+1} = Exp(phi_k)^T Phi_k and
// J_{k+1} = Exp(phi_k)^T J_k - Jr(phi_k) R_MI2 dt  (J_eM_db).
struct BiasSensitivity {
  Quat q_gyro = Quat::Identity();  // R_gyro (an estimate of R_OM)
  Mat3 Phi = Mat3::Identity();     // J_ek_e0
  Mat3 J = Mat3::Zero();           // J_ek_db [s]
};
inline void advance_bias_sensitivity(BiasSensitivity& s, const Mat3& R_MI2, const Vec3& omega_hat_I2, double dt) {
  const Vec3 phi = R_MI2 * omega_hat_I2 * dt;
  Quat dq;
  Mat3 Jr;
  exp_and_right_jacobian(phi, dq, Jr);
  const Mat3 dR_T = dq.toRotationMatrix().transpose();
  s.q_gyro = (s.q_gyro * dq).normalized();
  s.Phi = dR_T * s.Phi;
  s.J = dR_T * s.J - Jr * (R_MI2 * dt);
}

// Wraps an angle into (-pi, pi].
inline double wrap_angle(double a) {
  if (a > -kPi && a <= kPi) return a;
  a = std::remainder(a, 2.0 * kPi);
  return a <= -kPi ? a + 2.0 * kPi : a;
}

}  // namespace otsimu::models
