// Every process and measurement model of the filters against finite differences
// (tests/fusion/filters/jacobian_check.hpp). Central differences with h = 1e-6 leave an error of
// order h^2 |f'''| ~ 1e-12 plus rounding eps/h ~ 1e-10: 1e-7 separates a right Jacobian from a
// wrong one (a missing Jr, a sign or a transposed rotation all give errors >= 1e-3 here).
#include <catch2/catch.hpp>

#include "fusion/filters/models.hpp"
#include "fusion/so3.hpp"
#include "jacobian_check.hpp"

using namespace otsimu;
using testing::jacobian_mismatch;
using testing::numerical_jacobian;

namespace {

constexpr double kTol = 1e-7;

// O-frame rotation difference: Log(R_a R_b^T), the filters' dtheta_O.
Eigen::VectorXd rot_minus(const Quat& a, const Quat& b) { return so3::log(a * b.conjugate()); }

struct EskfState {
  Quat q;
  Vec3 b, s;
};
// The error-state perturbation of fusion/filter.hpp: R_true = Exp(dtheta_O) R, b + db, s + ds.
EskfState eskf_plus(const EskfState& x, const Eigen::VectorXd& d) {
  EskfState y = x;
  y.q = (so3::exp_quat(d.head<3>()) * x.q).normalized();
  y.b = x.b + d.segment<3>(3);
  y.s = x.s + d.segment<3>(6);
  return y;
}

const Mat3 kR_MI2 = so3::exp(Vec3(0.3, -0.5, 0.2));
const Mat3 kR_OI1 = so3::exp(Vec3(-0.1, 0.7, 0.4));
const EskfState kX{so3::exp_quat(Vec3(0.4, -0.3, 1.2)), Vec3(0.01, -0.02, 0.015), Vec3(0.01, -0.005, 0.02)};
const Vec3 kGyro(0.6, -1.1, 0.35);  // a fast turn (~1.3 rad/s) so Jr is far from I

}  // namespace

TEST_CASE("rotate_by_body_rate: A is the O-frame error's sensitivity to a rate error", "[filters][jacobian]") {
  // Input (dtheta_O of the start, domega_I2); output the O-frame error of the end.
  struct X {
    Quat q;
    Vec3 w;
  };
  const X x{kX.q, kGyro};
  const double dt = 0.05;
  const auto f = [&](const X& v) { return models::rotate_by_body_rate(v.q, kR_MI2, v.w, dt).q_OM; };
  const auto plus = [](const X& v, const Eigen::VectorXd& d) {
    return X{(so3::exp_quat(d.head<3>()) * v.q).normalized(), v.w + d.tail<3>()};
  };
  const Eigen::MatrixXd Jn = numerical_jacobian(x, 6, f, plus, rot_minus);
  Eigen::MatrixXd Ja(3, 6);
  Ja << Mat3::Identity(), models::rotate_by_body_rate(x.q, kR_MI2, x.w, dt).A;
  CHECK(jacobian_mismatch(Ja, Jn) < kTol);
}

TEST_CASE("exp_and_right_jacobian: the long series (th < 0.1), the short one and sincos agree with so3",
          "[filters][jacobian]") {
  // Both sides of the th^2 = 1e-2 switch, and the small angles an IMU step at rest gives.
  const Vec3 axis = Vec3(0.3, -0.8, 0.52).normalized();
  for (const double th : {0.0, 1e-9, 3e-6, 1e-5, 2e-5, 1e-3, 0.05, 0.0999999, 0.1, 0.1000001, 0.4, 2.0}) {
    const Vec3 phi = th * axis;
    Quat dq_short, dq_long;
    Mat3 Jr_short, Jr_long;
    models::exp_and_right_jacobian(phi, dq_short, Jr_short, false);
    models::exp_and_right_jacobian(phi, dq_long, Jr_long, true);
    INFO("th = " << th);
    // The two forms agree to a rounding; so3::right_jacobian computes 1 - cos th directly and
    // loses up to ~1e-11 to cancellation near th = 1e-5, hence its looser bound.
    CHECK((Jr_long - Jr_short).cwiseAbs().maxCoeff() < 1e-15);
    CHECK((dq_long.coeffs() - dq_short.coeffs()).cwiseAbs().maxCoeff() < 1e-15);
    for (const Quat& dq : {dq_short, dq_long}) {
      CHECK((dq.coeffs() - so3::exp_quat(phi).coeffs()).cwiseAbs().maxCoeff() < 1e-15);
      CHECK(std::abs(dq.norm() - 1.0) < 1e-15);
    }
    for (const Mat3& Jr : {Jr_short, Jr_long}) CHECK((Jr - so3::right_jacobian(phi)).cwiseAbs().maxCoeff() < 1e-10);
    const Quat q_small = models::exp_quat_small(phi);
    CHECK((q_small.coeffs() - so3::exp_quat(phi).coeffs()).cwiseAbs().maxCoeff() < 1e-15);
  }
}

TEST_CASE("rotate_by_body_rate: A is right beyond the series branch too (th > 0.1)", "[filters][jacobian]") {
  struct X {
    Quat q;
    Vec3 w;
  };
  const X x{kX.q, kGyro};
  const double dt = 0.2;  // |phi| ~ 0.26 rad
  const auto f = [&](const X& v) { return models::rotate_by_body_rate(v.q, kR_MI2, v.w, dt).q_OM; };
  const auto plus = [](const X& v, const Eigen::VectorXd& d) {
    return X{(so3::exp_quat(d.head<3>()) * v.q).normalized(), v.w + d.tail<3>()};
  };
  const Eigen::MatrixXd Jn = numerical_jacobian(x, 6, f, plus, rot_minus);
  Eigen::MatrixXd Ja(3, 6);
  Ja << Mat3::Identity(), models::rotate_by_body_rate(x.q, kR_MI2, x.w, dt).A;
  CHECK(jacobian_mismatch(Ja, Jn) < kTol);
}

TEST_CASE("eskf prediction: F has rows (I, B) and (0, I) with B = A (J_omega_bias, J_omega_scale)",
          "[filters][jacobian]") {
  const double dt = 0.01;
  // Output: (dtheta_O, db, ds) of the propagated nominal state.
  const auto f = [&](const EskfState& v) {
    EskfState y = v;
    y.q = models::rotate_by_body_rate(v.q, kR_MI2, models::corrected_rate_I2(kGyro, v.b, v.s), dt).q_OM;
    return y;
  };
  const auto minus = [](const EskfState& a, const EskfState& b) {
    Eigen::VectorXd d(9);
    d << so3::log(a.q * b.q.conjugate()), a.b - b.b, a.s - b.s;
    return d;
  };
  const Eigen::MatrixXd Jn = numerical_jacobian(kX, 9, f, eskf_plus, minus);
  const models::RotationStep step =
      models::rotate_by_body_rate(kX.q, kR_MI2, models::corrected_rate_I2(kGyro, kX.b, kX.s), dt);
  Eigen::MatrixXd Ja = Eigen::MatrixXd::Identity(9, 9);
  Ja.block<3, 3>(0, 3) = step.A * models::J_omega_bias(kX.s);
  Ja.block<3, 3>(0, 6) = step.A * models::J_omega_scale(kGyro, kX.b);
  CHECK(jacobian_mismatch(Ja, Jn) < kTol);
}

TEST_CASE("eskf OTS orientation model at an offset tau from the state's time", "[filters][jacobian]") {
  for (double tau : {0.0, 0.004, -0.003}) {
    const auto h = [&](const EskfState& v) {
      return models::rotate_by_body_rate(v.q, kR_MI2, models::corrected_rate_I2(kGyro, v.b, v.s), tau).q_OM;
    };
    const Eigen::MatrixXd Jn = numerical_jacobian(kX, 9, h, eskf_plus, rot_minus);
    const models::RotationStep pred =
        models::rotate_by_body_rate(kX.q, kR_MI2, models::corrected_rate_I2(kGyro, kX.b, kX.s), tau);
    Eigen::MatrixXd Ja(3, 9);
    Ja << Mat3::Identity(), pred.A * models::J_omega_bias(kX.s), pred.A * models::J_omega_scale(kGyro, kX.b);
    INFO("tau = " << tau);
    CHECK(jacobian_mismatch(Ja, Jn) < kTol);
  }
}

TEST_CASE("tilt model of Eq. (2): H_theta = -hat(h)", "[filters][jacobian]") {
  const Vec3 a1(0.3, -9.6, 1.2), a2(2.1, 0.4, 9.5);
  const auto h = [&](const EskfState& v) { return models::tilt_model(v.q, kR_MI2, kR_OI1, a1, a2).h_O; };
  const auto minus = [](const Vec3& a, const Vec3& b) { return Eigen::VectorXd(a - b); };
  const Eigen::MatrixXd Jn = numerical_jacobian(kX, 9, h, eskf_plus, minus);
  Eigen::MatrixXd Ja = Eigen::MatrixXd::Zero(3, 9);
  Ja.leftCols<3>() = models::tilt_model(kX.q, kR_MI2, kR_OI1, a1, a2).H_theta;
  CHECK(jacobian_mismatch(Ja, Jn) < kTol);
  // The tilt is observed, the rotation about gravity is not: H_theta h = 0.
  const models::TiltPrediction tp = models::tilt_model(kX.q, kR_MI2, kR_OI1, a1, a2);
  CHECK((tp.H_theta * tp.h_O).norm() < 1e-15);
}

TEST_CASE("paper: E maps Euler errors to O-frame rotation errors and is C_ref^-1 (Eq. 5)", "[filters][jacobian]") {
  for (const Vec3& rpy : {Vec3(0.2, -0.4, 1.1), Vec3(-2.9, 1.2, 3.0), Vec3(0.0, 0.0, 0.0)}) {
    const auto R = [](const Vec3& e) { return Quat(so3::euler_zyx_to_matrix(e)); };
    const auto plus = [](const Vec3& e, const Eigen::VectorXd& d) { return Vec3(e + d); };
    const Eigen::MatrixXd Jn = numerical_jacobian(rpy, 3, R, plus, rot_minus);
    const Mat3 E = models::euler_zyx_to_fixed_omega(rpy);
    INFO("rpy = " << rpy.transpose());
    CHECK(jacobian_mismatch(E, Jn) < kTol);
    CHECK((E * so3::euler_zyx_rates_from_fixed_omega(rpy) - Mat3::Identity()).norm() < 1e-12);
  }
}

TEST_CASE("paper: the OTS Euler measurement's Jacobian w.r.t. an O-frame error is C_ref", "[filters][jacobian]") {
  // z = euler(Exp(v) R): dz/dv = C_ref(theta), which is why the paper filter's R is C R_ots C^T.
  const Vec3 rpy(0.3, 0.5, -1.7);
  const Quat q(so3::euler_zyx_to_matrix(rpy));
  const auto z = [](const Quat& v) { return so3::matrix_to_euler_zyx(v.toRotationMatrix()); };
  const auto plus = [](const Quat& v, const Eigen::VectorXd& d) { return Quat(so3::exp_quat(d) * v); };
  const auto minus = [](const Vec3& a, const Vec3& b) { return Eigen::VectorXd(a - b); };
  const Eigen::MatrixXd Jn = numerical_jacobian(q, 3, z, plus, minus);
  CHECK(jacobian_mismatch(so3::euler_zyx_rates_from_fixed_omega(rpy), Jn) < kTol);
}

TEST_CASE("paper bias least squares: J_k and Phi_k are the sensitivities of e_k", "[filters][jacobian]") {
  // Integrate 40 steps of a varying rate with base bias b0; the truth differs by db (bias) and by
  // c (initial orientation, R_true0 = R_gyro0 Exp(c)). e_K = Log(R_gyro_K^T R_true_K).
  const double dt = 0.01;
  const Vec3 b0(0.01, -0.02, 0.005);
  const auto gyro_at = [](int k) { return Vec3(0.8 * std::sin(0.1 * k), -0.5 + 0.02 * k, 0.3 * std::cos(0.2 * k)); };
  const Quat q0 = so3::exp_quat(Vec3(0.2, 0.1, -0.4));
  models::BiasSensitivity s;
  s.q_gyro = q0;
  constexpr int K = 40;
  for (int k = 0; k < K; ++k) models::advance_bias_sensitivity(s, kR_MI2, gyro_at(k) - b0, dt);

  // Input (c, db) in the M frame / I2 axes; output e_K in M.
  const auto eK = [&](const Eigen::VectorXd& p) {
    Quat q_true = q0 * so3::exp_quat(p.head<3>());
    for (int k = 0; k < K; ++k) q_true = q_true * so3::exp_quat(kR_MI2 * (gyro_at(k) - b0 - p.tail<3>()) * dt);
    return Vec3(so3::log(s.q_gyro.conjugate() * q_true));
  };
  const auto plus = [](const Eigen::VectorXd& p, const Eigen::VectorXd& d) { return Eigen::VectorXd(p + d); };
  const auto minus = [](const Vec3& a, const Vec3& b) { return Eigen::VectorXd(a - b); };
  const Eigen::MatrixXd Jn = numerical_jacobian(Eigen::VectorXd(Eigen::VectorXd::Zero(6)), 6, eK, plus, minus);
  Eigen::MatrixXd Ja(3, 6);
  Ja << s.Phi, s.J;
  CHECK(jacobian_mismatch(Ja, Jn) < kTol);
  // And the integrated rotation itself is the product of the steps.
  Quat q = q0;
  for (int k = 0; k < K; ++k) q = q * so3::exp_quat(kR_MI2 * (gyro_at(k) - b0) * dt);
  CHECK(so3::angle_between(q, s.q_gyro) < 1e-12);
}

TEST_CASE("wrap_angle maps into -pi < angle <= pi", "[filters]") {
  CHECK(models::wrap_angle(kPi) == Approx(kPi));
  CHECK(models::wrap_angle(-kPi) == Approx(kPi));
  CHECK(models::wrap_angle(3.0 * kPi + 0.1) == Approx(-kPi + 0.1));
  CHECK(models::wrap_angle(-0.3) == -0.3);
  CHECK(models::wrap_angle(2.0 * kPi - 0.2) == Approx(-0.2));
}
