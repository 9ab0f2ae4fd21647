#include "fusion/filters/eskf_position.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "fusion/filters/chi2.hpp"
#include "fusion/filters/models.hpp"
#include "fusion/so3.hpp"

namespace otsimu {
namespace {

constexpr int kTheta = 0, kBg = 3, kP = 6, kV = 9, kBa = 12, kC = 15, kEa = 18, kEg = 27, kAs = 36, kAc = 39, kG = 42;

// d(-E y)/d vec(E) (row-major vec): row i holds -y in columns 3i..3i+2.
Eigen::Matrix<double, 3, 9> intrinsics_jacobian(const Vec3& y) {
  Eigen::Matrix<double, 3, 9> J = Eigen::Matrix<double, 3, 9>::Zero();
  for (int i = 0; i < 3; ++i) J.block<1, 3>(i, 3 * i) = -y.transpose();
  return J;
}

void add_vec(Mat3& E, const Eigen::Matrix<double, 9, 1>& d) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) E(i, j) += d[3 * i + j];
}

void intrinsics_prior(Eigen::Ref<Eigen::Matrix<double, 9, 9>> P, double scale, double mis) {
  P.setZero();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) P(3 * i + j, 3 * i + j) = i == j ? scale * scale : mis * mis;
}

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("EskfPositionOptions: " + what);
}

}  // namespace

EskfPositionFilter::Setup EskfPositionFilter::make_setup(const FilterConfig& config, const EskfPositionOptions& o,
                                                         const FusionCalibration& calib) {
  Setup s;
  static_cast<detail::FilterSetup&>(s) = detail::filter_setup(config, calib);
  const PortConstraintOptions& c = o.constraint;
  require(o.p_MI2_M.allFinite(), "p_MI2_M must be finite");
  require(o.shaft_dir_M.allFinite() && o.shaft_dir_M.norm() > 1e-9, "shaft_dir_M must be a non-zero vector");
  require(o.gravity_dir_O.allFinite() && o.gravity_dir_O.norm() > 1e-9, "gravity_dir_O must be a non-zero vector");
  require(o.initial_accel_bias_sigma_m_s2 > 0 && o.initial_velocity_sigma_m_s > 0, "initial sigmas must be > 0");
  require(o.accel_scale_sigma >= 0 && o.accel_misalignment_sigma_rad >= 0 && o.gyro_scale_sigma >= 0 &&
              o.gyro_misalignment_sigma_rad >= 0, "intrinsics sigmas must be >= 0");
  require(o.gravity_dir_cov_O.allFinite() && (o.gravity_dir_cov_O - o.gravity_dir_cov_O.transpose()).norm() <= 1e-12 &&
              o.gravity_dir_cov_O.selfadjointView<Eigen::Lower>().eigenvalues().minCoeff() >= -1e-15,
          "gravity_dir_cov_O must be a finite symmetric positive semi-definite matrix");
  require(o.gate_probability > 0 && o.gate_probability <= 1, "gate_probability must be in (0, 1]");
  require(c.interval_s >= 0 && std::isfinite(c.interval_s), "constraint.interval_s must be >= 0");
  require(c.model_sigma_m > 0 && std::isfinite(c.model_sigma_m), "constraint.model_sigma_m must be > 0");
  require(c.port_motion_sigma_m >= 0 && c.port_motion_tau_s > 0, "constraint.port_motion_* out of range");
  require(c.min_condition > 0 && c.min_condition < 1, "constraint.min_condition must be in (0, 1)");
  require(c.port_motion_period_s >= 0 && std::isfinite(c.port_motion_period_s),
          "constraint.port_motion_period_s must be >= 0");
  require(c.periodic_residual_sigma_m >= 0 && std::isfinite(c.periodic_residual_sigma_m),
          "constraint.periodic_residual_sigma_m must be >= 0");
  s.opt = o;
  s.opt.gravity_dir_O.normalize();
  s.R_OI1 = calib.q_OI1.normalized().toRotationMatrix();
  s.u_M = o.shaft_dir_M.normalized();
  // Two unit vectors across the shaft: e1 from the least aligned axis.
  Eigen::Index k = 0;
  s.u_M.cwiseAbs().minCoeff(&k);
  s.e1_M = s.u_M.cross(Vec3::Unit(k)).normalized();
  s.e2_M = s.u_M.cross(s.e1_M);
  s.t_M = calib.p_MT_M;
  require(c.port_motion_dir_O.allFinite(), "constraint.port_motion_dir_O must be finite");
  const double nd = c.port_motion_dir_O.norm();
  s.port_motion_shape = nd > 1e-9 ? Mat3(c.port_motion_dir_O * c.port_motion_dir_O.transpose() / (nd * nd)) : Mat3::Identity();
  s.gate6 = chi2_quantile(o.gate_probability, 6);
  s.gate2 = chi2_quantile(o.gate_probability, 2);
  const double sp = config.noise.ots_position_sigma_m, st = config.noise.ots_orientation_sigma_rad * 0.25;
  s.line_sigma = c.line_sigma_m >= 0 ? c.line_sigma_m : std::sqrt(sp * sp + st * st);
  s.accel_bias_psd = continuous_noise(config.noise).accel_bias_psd;
  return s;
}

EskfPositionFilter::EskfPositionFilter(const FilterConfig& config, const EskfPositionOptions& options,
                                       const FusionCalibration& calibration)
    : setup_(make_setup(config, options, calibration)) {
  reset();
}

void EskfPositionFilter::reset() {
  run_ = Run{};
  run_.port_ls = characterisation::PortEstimate(setup_.line_sigma, setup_.opt.constraint.min_condition);
  const double period = setup_.opt.constraint.port_motion_period_s;
  run_.port_periodic = characterisation::PeriodicPortEstimate(period > 0 ? 2.0 * kPi / period : 1.0, setup_.line_sigma,
                                                              setup_.opt.constraint.min_condition);
}

Vec3 EskfPositionFilter::gravity_O() const {
  if (run_.a1_count == 0) return kStandardGravity * setup_.opt.gravity_dir_O;
  const Vec3 mean = run_.a1_sum / static_cast<double>(run_.a1_count);
  const Vec3 a1 = setup_.calib.accel_correction_I1 * (mean - setup_.calib.accel_bias_I1);  // Eq. (1)
  const Vec3 up_O = setup_.R_OI1 * a1;                                                      // Eq. (2)
  const double n = up_O.norm();
  return n > 0 ? Vec3(-kStandardGravity * up_O / n) : Vec3(kStandardGravity * setup_.opt.gravity_dir_O);
}

void EskfPositionFilter::initialise(const OtsSample& ots) {
  State& x = run_.x;
  x = State{};
  x.q_OM = ots.q_OM.normalized();
  x.p = ots.p_OM_O + x.q_OM * setup_.opt.p_MI2_M;
  x.bg = setup_.calib.gyro_bias_I2;
  x.P.block<3, 3>(kTheta, kTheta) = setup_.R_ots;
  const double sb = setup_.config.initial_gyro_bias_sigma_rad_s;
  x.P.block<3, 3>(kBg, kBg) = Mat3::Identity() * sb * sb;
  x.P.block<3, 3>(kP, kP) = ots_position_covariance(setup_.config.noise);
  const double sv = setup_.opt.initial_velocity_sigma_m_s, sa = setup_.opt.initial_accel_bias_sigma_m_s2;
  x.P.block<3, 3>(kV, kV) = Mat3::Identity() * sv * sv;
  x.P.block<3, 3>(kBa, kBa) = Mat3::Identity() * sa * sa;
  intrinsics_prior(x.P.block<9, 9>(kEa, kEa), setup_.opt.accel_scale_sigma, setup_.opt.accel_misalignment_sigma_rad);
  intrinsics_prior(x.P.block<9, 9>(kEg, kEg), setup_.opt.gyro_scale_sigma, setup_.opt.gyro_misalignment_sigma_rad);
  x.P.block<3, 3>(kG, kG) = kStandardGravity * kStandardGravity * setup_.opt.gravity_dir_cov_O;
  x.initialised = true;
  if (!run_.have_imu2) run_.t_ns = ots.t_ns;
}

// One IMU2 interval (t - dt, t]: the rotation as the eskf's (models::rotate_by_body_rate), the
// specific force turned by the mid-interval attitude, constant acceleration over dt.
void EskfPositionFilter::propagate(const Vec3& gyro, const Vec3& accel, double dt) {
  State& x = run_.x;
  const Vec3 w = rate(gyro);
  const models::RotationStep step = models::rotate_by_body_rate(x.q_OM, setup_.R_MI2, w, dt);
  const Mat3 R_mid = x.q_OM.toRotationMatrix() * setup_.R_MI2 * so3::exp(0.5 * dt * w);
  const Vec3 y = setup_.calib.accel_correction_I2 * (accel - setup_.calib.accel_bias_I2);
  const Vec3 f = (Mat3::Identity() - x.Ea) * y - x.ba;
  const Vec3 Rf = R_mid * f;
  const Vec3 a = Rf + gravity_O() + x.g_corr;
  x.p += x.v * dt + 0.5 * dt * dt * a;
  x.v += a * dt;
  x.q_OM = step.q_OM.normalized();
  const PortConstraintOptions& co = setup_.opt.constraint;
  const double sigma_c = port_motion_sigma(run_.port_follows_periodic);
  const double phi = sigma_c > 0 ? std::exp(-dt / co.port_motion_tau_s) : 1.0;
  x.c = x.c_mean + phi * (x.c - x.c_mean);

  MatN F = MatN::Identity();
  F.block<3, 3>(kTheta, kBg) = -step.A;
  const Mat3 hRf = so3::hat(Rf);
  F.block<3, 3>(kP, kV) = Mat3::Identity() * dt;
  F.block<3, 3>(kP, kTheta) = -0.5 * dt * dt * hRf;
  F.block<3, 3>(kP, kBa) = -0.5 * dt * dt * R_mid;
  F.block<3, 3>(kV, kTheta) = -dt * hRf;
  F.block<3, 3>(kV, kBa) = -dt * R_mid;
  F.block<3, 3>(kP, kG) = Mat3::Identity() * (0.5 * dt * dt);
  F.block<3, 3>(kV, kG) = Mat3::Identity() * dt;
  F.block<3, 3>(kC, kC) = Mat3::Identity() * phi;
  const Eigen::Matrix<double, 3, 9> RJa = R_mid * intrinsics_jacobian(y);
  F.block<3, 9>(kP, kEa) = 0.5 * dt * dt * RJa;
  F.block<3, 9>(kV, kEa) = dt * RJa;
  F.block<3, 9>(kTheta, kEg) = step.A * intrinsics_jacobian(gyro - x.bg);
  const MatN FP = F.lazyProduct(x.P);
  x.P = FP.lazyProduct(F.transpose());
  const double qa = setup_.accel_psd;
  x.P.block<3, 3>(kTheta, kTheta).diagonal().array() += (setup_.gyro_psd + setup_.gyro_rate_psd * w.squaredNorm()) * dt;
  x.P.block<3, 3>(kBg, kBg).diagonal().array() += setup_.bias_psd * dt;
  x.P.block<3, 3>(kP, kP).diagonal().array() += qa * dt * dt * dt / 3.0;
  x.P.block<3, 3>(kP, kV).diagonal().array() += qa * dt * dt / 2.0;
  x.P.block<3, 3>(kV, kP).diagonal().array() += qa * dt * dt / 2.0;
  x.P.block<3, 3>(kV, kV).diagonal().array() += qa * dt;
  x.P.block<3, 3>(kBa, kBa).diagonal().array() += setup_.accel_bias_psd * dt;
  if (run_.port_set) {
    const double s2 = sigma_c * sigma_c;
    x.P.block<3, 3>(kC, kC) += s2 * (1.0 - phi * phi) * setup_.port_motion_shape;
  }
  detail::symmetrize(x.P);
  ++run_.diag.predictions;
}

// Eq. (3)-(4) in error-state form for an M-dimensional measurement: K = P H^T S^-1 (Cholesky),
// Joseph form, injection, the reset Jacobian G = I + hat(dtheta)/2 on the orientation block.
template <int M>
bool EskfPositionFilter::kalman_update(const Eigen::Matrix<double, M, 1>& r, const Eigen::Matrix<double, M, kDim>& H,
                                       const Eigen::Matrix<double, M, M>& R, double gate, double& nis) {
  State& x = run_.x;
  const Eigen::Matrix<double, kDim, M> PHt = x.P.lazyProduct(H.transpose());
  const Eigen::Matrix<double, M, M> S = H.lazyProduct(PHt) + R;
  const Eigen::LLT<Eigen::Matrix<double, M, M>> llt(S);
  if (llt.info() != Eigen::Success) {
    ++run_.diag.numerical_repairs;
    return false;
  }
  nis = r.dot(llt.solve(r));
  if (!(nis <= gate)) return false;
  const Eigen::Matrix<double, kDim, M> K = llt.solve(PHt.transpose()).transpose();
  const VecN dx = K * r;
  const MatN IKH = MatN::Identity() - K.lazyProduct(H);
  const MatN X = IKH.lazyProduct(x.P);
  x.P = X.lazyProduct(IKH.transpose());
  x.P += K.lazyProduct(R).lazyProduct(K.transpose());
  const Vec3 dth = dx.template segment<3>(kTheta);
  x.q_OM = (so3::exp_quat(dth) * x.q_OM).normalized();
  x.bg += dx.template segment<3>(kBg);
  x.p += dx.template segment<3>(kP);
  x.v += dx.template segment<3>(kV);
  x.ba += dx.template segment<3>(kBa);
  if (run_.port_set) x.c += dx.template segment<3>(kC);
  if (run_.port_follows_periodic) {
    x.as += dx.template segment<3>(kAs);
    x.ac += dx.template segment<3>(kAc);
  }
  add_vec(x.Ea, dx.template segment<9>(kEa));
  x.g_corr += dx.template segment<3>(kG);
  add_vec(x.Eg, dx.template segment<9>(kEg));
  const Vec3 h = 0.5 * dth;
  for (int j = 0; j < kDim; ++j) {
    const Vec3 y = x.P.block<3, 1>(kTheta, j);
    x.P.block<3, 1>(kTheta, j) = y + h.cross(y);
  }
  for (int i = 0; i < kDim; ++i) {
    const Vec3 y = x.P.block<1, 3>(i, kTheta).transpose();
    x.P.block<1, 3>(i, kTheta) = (y + h.cross(y)).transpose();
  }
  detail::symmetrize(x.P);
  return true;
}

EskfPositionFilter::Constraint EskfPositionFilter::constraint_model(const Quat& q_OM, const Vec3& p, const Vec3& c) const {
  const Mat3 R = q_OM.normalized().toRotationMatrix();
  const Vec3 w = c - p;
  const Vec3 m = R.transpose() * w - (setup_.t_M - setup_.opt.p_MI2_M);
  Eigen::Matrix<double, 2, 3> Et;
  Et.row(0) = setup_.e1_M.transpose();
  Et.row(1) = setup_.e2_M.transpose();
  Constraint out;
  out.h = Et * m;
  out.H.setZero();
  const Eigen::Matrix<double, 2, 3> EtRt = Et * R.transpose();
  out.H.block<2, 3>(0, kTheta) = EtRt * so3::hat(w);  // R_true^T w ~ R^T w + R^T [w]x dtheta
  out.H.block<2, 3>(0, kP) = -EtRt;
  out.H.block<2, 3>(0, kC) = EtRt;
  return out;
}

EskfPositionFilter::Constraint EskfPositionFilter::constraint_model(const Quat& q_OM, const Vec3& p, const Vec3& c,
                                                                   const Vec3& a_s, const Vec3& a_c, double sin_phase,
                                                                   double cos_phase) const {
  Constraint out = constraint_model(q_OM, p, c + sin_phase * a_s + cos_phase * a_c);
  out.H.block<2, 3>(0, kAs) = sin_phase * out.H.block<2, 3>(0, kC);
  out.H.block<2, 3>(0, kAc) = cos_phase * out.H.block<2, 3>(0, kC);
  return out;
}

Vec3 EskfPositionFilter::port_now() const {
  if (!run_.port_follows_periodic) return run_.x.c;
  const double a = run_.port_periodic.phase(ns_to_s(run_.t_ns));
  return run_.x.c + std::sin(a) * run_.x.as + std::cos(a) * run_.x.ac;
}

Eigen::Matrix<double, 3, 9> EskfPositionFilter::port_jacobian() const {
  double s = 0.0, c = 0.0;
  if (run_.port_follows_periodic) {
    const double a = run_.port_periodic.phase(ns_to_s(run_.t_ns));
    s = std::sin(a);
    c = std::cos(a);
  }
  Eigen::Matrix<double, 3, 9> J;
  J << Mat3::Identity(), s * Mat3::Identity(), c * Mat3::Identity();
  return J;
}

void EskfPositionFilter::apply_constraint() {
  const PortConstraintOptions& co = setup_.opt.constraint;
  if (!co.enabled || !run_.port_set || !run_.x.initialised) return;
  if (!run_.occluded && !co.while_visible) return;
  if (run_.have_constraint_t && ns_to_s(run_.t_ns - run_.last_constraint_t) < co.interval_s - 1e-9) return;
  const double a = run_.port_follows_periodic ? run_.port_periodic.phase(ns_to_s(run_.t_ns)) : 0.0;
  const Constraint k = run_.port_follows_periodic
                           ? constraint_model(run_.x.q_OM, run_.x.p, run_.x.c, run_.x.as, run_.x.ac, std::sin(a), std::cos(a))
                           : constraint_model(run_.x.q_OM, run_.x.p, run_.x.c);
  const Eigen::Matrix2d R = Eigen::Matrix2d::Identity() * co.model_sigma_m * co.model_sigma_m;
  double nis = 0.0;
  const Eigen::Vector2d r = -k.h;
  if (kalman_update<2>(r, k.H, R, setup_.gate2, nis)) ++run_.constraint_updates;
  run_.last_constraint_nis = nis;
  run_.have_constraint_t = true;
  run_.last_constraint_t = run_.t_ns;
}

// The port state c = c_O with covariance cov plus the motion model's (Gauss-Markov, or what the
// fitted sine leaves), uncorrelated with the rest; the breathing's amplitudes zero and out of the
// estimate (a fixed port) until set_port_from_lines puts them back.
void EskfPositionFilter::place_port(const Vec3& c_O, const Mat3& cov, bool periodic) {
  State& x = run_.x;
  x.c = c_O;
  x.c_mean = c_O;
  x.as.setZero();
  x.ac.setZero();
  for (const int k : {kC, kAs, kAc}) {
    x.P.block<3, kDim>(k, 0).setZero();
    x.P.block<kDim, 3>(0, k).setZero();
  }
  const double s = port_motion_sigma(periodic);
  x.P.block<3, 3>(kC, kC) = cov + s * s * setup_.port_motion_shape;
  run_.port_set = true;
  run_.port_follows_periodic = periodic;
}

void EskfPositionFilter::set_port(const Vec3& c_O, const Mat3& cov) { place_port(c_O, cov, false); }

// The port when the marker is first hidden, from the lines seen so far: with a breathing period
// given and its fit conditioned, c0 and the two amplitudes of the fitted sine as states with the
// fit's joint 9 x 9 covariance (the port then follows c + a_s sin + a_c cos); else the fixed port's
// least squares, with the Gauss-Markov motion.
void EskfPositionFilter::set_port_from_lines() {
  const characterisation::PeriodicPortEstimate& pp = run_.port_periodic;
  if (setup_.opt.constraint.port_motion_period_s > 0 && pp.ok()) {
    const characterisation::PeriodicPortEstimate::Vec9 v = pp.parameters();
    const characterisation::PeriodicPortEstimate::Mat9 C = pp.parameter_covariance();
    place_port(v.head<3>(), C.block<3, 3>(0, 0), true);
    State& x = run_.x;
    x.as = v.segment<3>(3);
    x.ac = v.segment<3>(6);
    constexpr int idx[3] = {kC, kAs, kAc};
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        if (i > 0 || j > 0) x.P.block<3, 3>(idx[i], idx[j]) = C.block<3, 3>(3 * i, 3 * j);
  } else if (run_.port_ls.ok()) {
    place_port(run_.port_ls.port(), run_.port_ls.covariance(), false);
  }
}

void EskfPositionFilter::predict(const ImuSample& imu) {
  if (!detail::is_finite(imu)) {
    ++run_.diag.numerical_repairs;
    return;
  }
  if (!run_.imu_guards.accept(imu, run_.diag)) return;
  if (imu.imu == ImuId::I1) {
    run_.a1_sum += imu.accel_m_s2;
    ++run_.a1_count;
    return;
  }
  if (run_.have_imu2 && run_.x.initialised && imu.t_ns > run_.t_ns)
    propagate(imu.gyro_rad_s, imu.accel_m_s2, ns_to_s(imu.t_ns - run_.t_ns));
  if (!run_.have_imu2 || imu.t_ns > run_.t_ns) run_.t_ns = imu.t_ns;
  run_.have_imu2 = true;
  run_.last_gyro = imu.gyro_rad_s;
  apply_constraint();
  if (!run_.x.P.allFinite()) run_.diag.healthy = false;
}

void EskfPositionFilter::update(const OtsSample& ots) {
  if (!run_.ots_guard.accept(ots.t_ns, run_.diag)) return;
  run_.diag.last_update_accepted = false;
  if (!ots.visible) {
    ++run_.diag.ots_occluded;
    if (!run_.occluded && setup_.opt.constraint.enabled) set_port_from_lines();
    run_.occluded = true;
    return;
  }
  if (!detail::is_usable(ots)) {
    ++run_.diag.numerical_repairs;
    return;
  }
  run_.occluded = false;
  const Quat q = ots.q_OM.normalized();
  run_.port_ls.add_line(ots.p_OM_O + q * setup_.t_M, q * setup_.u_M);
  if (setup_.opt.constraint.port_motion_period_s > 0)
    run_.port_periodic.add_line(ns_to_s(ots.t_ns), ots.p_OM_O + q * setup_.t_M, q * setup_.u_M);
  if (!run_.x.initialised) {
    initialise(ots);
    run_.diag.last_update_accepted = true;
    ++run_.diag.ots_accepted;
    return;
  }
  apply_ots(ots);
}

// The frame at t_m against the state at t (tau = t_m - t) through the first-order prediction
// R(t_m) = R Exp(R_MI2 w tau), p_M(t_m) = p + v tau - R(t_m) p_MI2_M:
//   r = [Log(R_z R_pred^T); p_z - p_M],  H = [I -A 0 0 0 0; [R r_M]x 0 I tau I 0 0].
void EskfPositionFilter::apply_ots(const OtsSample& ots) {
  State& x = run_.x;
  const double tau = ns_to_s(ots.t_ns - run_.t_ns);
  const Vec3 w = rate(run_.last_gyro);
  const models::RotationStep pred = models::rotate_by_body_rate(x.q_OM, setup_.R_MI2, w, tau);
  const Vec3 lever = pred.q_OM * setup_.opt.p_MI2_M;
  Eigen::Matrix<double, 6, 1> r;
  r.head<3>() = so3::log(ots.q_OM.normalized() * pred.q_OM.conjugate());
  r.tail<3>() = ots.p_OM_O - (x.p + x.v * tau - lever);
  Eigen::Matrix<double, 6, kDim> H = Eigen::Matrix<double, 6, kDim>::Zero();
  H.block<3, 3>(0, kTheta).setIdentity();
  H.block<3, 3>(0, kBg) = -pred.A;
  H.block<3, 9>(0, kEg) = pred.A * intrinsics_jacobian(run_.last_gyro - x.bg);
  H.block<3, 3>(3, kTheta) = so3::hat(lever);
  H.block<3, 3>(3, kP).setIdentity();
  H.block<3, 3>(3, kV) = Mat3::Identity() * tau;
  Eigen::Matrix<double, 6, 6> R = Eigen::Matrix<double, 6, 6>::Zero();
  R.block<3, 3>(0, 0) = setup_.R_ots;
  R.block<3, 3>(0, 0).diagonal().array() += setup_.gyro_psd * std::abs(tau);
  R.block<3, 3>(3, 3) = ots_position_covariance(setup_.config.noise);
  double nis = 0.0;
  const bool ok = kalman_update<6>(r, H, R, setup_.gate6, nis);
  run_.diag.last_nis = nis;
  run_.diag.last_nis_dof = 6;
  run_.diag.last_update_accepted = ok;
  if (ok) {
    ++run_.diag.ots_accepted;
    apply_constraint();
  } else {
    ++run_.diag.ots_gated;
  }
}

FilterEstimate EskfPositionFilter::estimate() const {
  const State& x = run_.x;
  FilterEstimate e;
  e.t_ns = run_.t_ns;
  e.initialised = x.initialised;
  e.q_OM = x.q_OM;
  e.cov_theta_O = x.P.block<3, 3>(kTheta, kTheta);
  e.gyro_bias_I2 = x.bg;
  e.cov_gyro_bias = x.P.block<3, 3>(kBg, kBg);
  e.p_OM_O = x.p - x.q_OM * setup_.opt.p_MI2_M;
  e.p_OT_O = x.p + x.q_OM * (setup_.t_M - setup_.opt.p_MI2_M);
  return e;
}

PositionEstimate EskfPositionFilter::position_estimate() const {
  const State& x = run_.x;
  PositionEstimate e;
  e.p_OI2_O = x.p;
  e.v_O = x.v;
  e.accel_bias_I2 = x.ba;
  e.port_O = port_now();
  e.port_set = run_.port_set;
  e.port_periodic = run_.port_follows_periodic;
  const Eigen::Matrix<double, 3, 9> Jc = port_jacobian();
  Eigen::Matrix<double, 9, 9> Pc;
  constexpr int idx[3] = {kC, kAs, kAc};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) Pc.block<3, 3>(3 * i, 3 * j) = x.P.block<3, 3>(idx[i], idx[j]);
  e.cov_port = Jc * Pc * Jc.transpose();
  // tip = p + R (t_M - p_MI2_M): d tip = dp - [R (t_M - p_MI2_M)]x dtheta.
  Eigen::Matrix<double, 3, kDim> J = Eigen::Matrix<double, 3, kDim>::Zero();
  J.block<3, 3>(0, kTheta) = -so3::hat(x.q_OM * (setup_.t_M - setup_.opt.p_MI2_M));
  J.block<3, 3>(0, kP).setIdentity();
  e.cov_tip = J * x.P * J.transpose();
  e.last_constraint_nis = run_.last_constraint_nis;
  e.constraint_updates = run_.constraint_updates;
  return e;
}

template bool EskfPositionFilter::kalman_update<2>(const Eigen::Matrix<double, 2, 1>&, const Eigen::Matrix<double, 2, kDim>&,
                                                   const Eigen::Matrix<double, 2, 2>&, double, double&);
template bool EskfPositionFilter::kalman_update<6>(const Eigen::Matrix<double, 6, 1>&, const Eigen::Matrix<double, 6, kDim>&,
                                                   const Eigen::Matrix<double, 6, 6>&, double, double&);

}  // namespace otsimu
