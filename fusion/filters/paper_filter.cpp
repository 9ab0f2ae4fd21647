#include "fusion/filters/paper_filter.hpp"

#include <cmath>
#include <cstring>

#include <Eigen/Cholesky>

#include "fusion/so3.hpp"

namespace otsimu {

PaperFilter::Setup PaperFilter::make_setup(const FilterConfig& config, const FusionCalibration& calibration) {
  Setup s;
  static_cast<detail::FilterSetup&>(s) = detail::filter_setup(config, calibration);
  s.ots_var = s.R_ots.trace() / 3.0;
  s.pitch_limit_rad = config.paper.pitch_limit_deg * kRadPerDeg;
  return s;
}

PaperFilter::PaperFilter(const FilterConfig& config, const FusionCalibration& calibration)
    : setup_(make_setup(config, calibration)) {
  reset();
}

void PaperFilter::reset() {
  run_ = Run{};
  run_.bias = setup_.calib.gyro_bias_I2;
  const double sb = setup_.config.initial_gyro_bias_sigma_rad_s;
  run_.bias_cov = Mat3::Identity() * (sb * sb);
  run_.b_base = run_.bias;
}

bool PaperFilter::near_singularity(const Vec3& theta) const { return std::abs(theta.y()) >= setup_.pitch_limit_rad; }

// C_ref of Eq. (5) with the pitch held inside the limit, for the covariance maps only.
Mat3 PaperFilter::c_ref_clamped(const Vec3& theta) const {
  Vec3 t = theta;
  t.y() = std::clamp(t.y(), -setup_.pitch_limit_rad, setup_.pitch_limit_rad);
  return c_ref_at(t);
}

const Mat3& PaperFilter::cached(ThetaMap& map, const Vec3& theta, Mat3 (*evaluate)(const Vec3&)) {
  // Compared bit for bit: +0 and -0 are equal as numbers but not as arguments (sin and tan keep the
  // sign, and an atan2 downstream can turn it into +-pi).
  if (std::memcmp(map.theta.data(), theta.data(), sizeof(double) * 3) != 0) {
    map.value = evaluate(theta);
    map.theta = theta;
  }
  return map.value;
}
const Mat3& PaperFilter::rotation_at(const Vec3& theta) const {
  return cached(rotation_, theta, &so3::euler_zyx_to_matrix);
}
const Mat3& PaperFilter::c_ref_at(const Vec3& theta) const {
  return cached(c_ref_, theta, &so3::euler_zyx_rates_from_fixed_omega);
}
const Mat3& PaperFilter::e_at(const Vec3& theta) const { return cached(e_, theta, &models::euler_zyx_to_fixed_omega); }

void PaperFilter::predict(const ImuSample& imu) {
  if (!detail::is_finite(imu)) {
    ++run_.diag.numerical_repairs;  // a non-finite input is dropped, never integrated
    return;
  }
  if (!run_.imu_guards.accept(imu, run_.diag)) return;
  if (imu.imu == ImuId::I1) return;  // the paper's filter uses IMU2's gyro only
  if (!run_.have_time) {
    run_.have_time = true;
    run_.t_ns = imu.t_ns;
    return;
  }
  if (imu.t_ns <= run_.t_ns) return;  // older than an OTS-only start
  const double dt = ns_to_s(imu.t_ns - run_.t_ns);
  run_.t_ns = imu.t_ns;
  if (!run_.initialised) return;

  // Eq. (5): theta_t = run_.theta{t-1} + dt C_ref(theta) R_OM(theta) R_MI2 (omega_I2 - omega_bias), with
  // C_ref R_OM evaluated at the interval's midpoint run_.theta{t-1/2} (explicit midpoint rule; the
  // paper does not say where). The reading is the mean rate over the interval ending at its stamp.
  const Vec3 omega_M = setup_.R_MI2 * (imu.gyro_rad_s - run_.bias);
  const Vec3 omega_O = rotation_at(run_.theta) * omega_M;
  const Vec3 theta_mid = run_.theta + (0.5 * dt) * c_ref_at(run_.theta) * omega_O;
  if (!near_singularity(run_.theta) && !near_singularity(theta_mid)) {
    run_.theta += dt * so3::euler_zyx_rates_from_fixed_omega(theta_mid) *
              (so3::euler_zyx_to_matrix(theta_mid) * omega_M);
    run_.theta.x() = models::wrap_angle(run_.theta.x());
    run_.theta.z() = models::wrap_angle(run_.theta.z());
    if (std::abs(run_.theta.y()) > 0.5 * kPi) {
      // Stepped over the pole: the same rotation with pitch back in [-90, 90] deg.
      run_.theta = so3::matrix_to_euler_zyx(so3::euler_zyx_to_matrix(run_.theta));
    }
  } else {
    // At the Euler singularity Eq. (5) cannot be evaluated: rotate on SO(3), re-extract.
    if (!run_.in_singular) ++run_.diag.numerical_repairs;
    run_.in_singular = true;
    run_.theta = so3::matrix_to_euler_zyx(so3::exp(omega_O * dt) * rotation_at(run_.theta));
  }
  if (!near_singularity(run_.theta)) run_.in_singular = false;

  // P^- = A P A^T + Q with A = I, Q = C_ref (sigma_g^2 dt I) C_ref^T.
  const Mat3 C = c_ref_clamped(run_.theta);
  run_.P += (setup_.gyro_psd * dt) * C * C.transpose();
  ++run_.diag.predictions;

  if (run_.window_open) models::advance_bias_sensitivity(run_.sens, setup_.R_MI2, imu.gyro_rad_s - run_.b_base, dt);
  check_health();
}

void PaperFilter::update(const OtsSample& ots) {
  if (!run_.ots_guard.accept(ots.t_ns, run_.diag)) return;
  run_.diag.last_update_accepted = false;
  if (!ots.visible) {
    // opt = 1: H neglects the OTS; the estimate is the IMU prediction. The visible window ends.
    ++run_.diag.ots_occluded;
    if (run_.window_open) close_window();
    return;
  }
  if (!detail::is_usable(ots)) {
    ++run_.diag.numerical_repairs;
    return;
  }
  run_.have_position = true;
  run_.p_OM_O = ots.p_OM_O;
  if (!run_.have_time) {
    run_.have_time = true;
    run_.t_ns = ots.t_ns;
  }
  const Quat q_z = ots.q_OM.normalized();
  const Vec3 z = so3::matrix_to_euler_zyx(q_z.toRotationMatrix());

  if (!run_.initialised || near_singularity(run_.theta) || near_singularity(z)) {
    // First frame, or at the singularity where Euler differences mean nothing: take the OTS.
    if (run_.initialised && !run_.in_singular) ++run_.diag.numerical_repairs;
    run_.in_singular = run_.initialised && (near_singularity(run_.theta) || near_singularity(z));
    run_.theta = z;
    const Mat3 C = c_ref_clamped(z);
    run_.P = C * setup_.R_ots * C.transpose();
    run_.initialised = true;
  } else {
    // Eq. (3): K = P^- H^T (H P^- H^T + R)^-1 with H = I (opt = 0), R = C_ref R_ots C_ref^T.
    const Mat3 C = c_ref_at(run_.theta);
    const Mat3 R = C * setup_.R_ots * C.transpose();
    const Mat3 S = run_.P + R;
    detail::Cholesky3 chol;
    if (!chol.compute(S)) {
      ++run_.diag.numerical_repairs;
      return;
    }
    // Eq. (4): x = x^- + K (z - H x^-), the innovation wrapped component by component.
    Vec3 nu = z - run_.theta;
    for (int i = 0; i < 3; ++i) nu[i] = models::wrap_angle(nu[i]);
    run_.diag.last_nis = nu.dot(chol.solve(nu));
    run_.diag.last_nis_dof = 3;
    const Mat3 K = chol.solve<3>(run_.P).transpose();  // P S^-1 (P, S symmetric)
    run_.theta += K * nu;
    run_.theta.x() = models::wrap_angle(run_.theta.x());
    run_.theta.z() = models::wrap_angle(run_.theta.z());
    const Mat3 IK = Mat3::Identity() - K;
    run_.P = IK * run_.P * IK.transpose() + K * R * K.transpose();  // Joseph form of (I - K H) P^-
    detail::symmetrize(run_.P);
  }
  run_.diag.last_update_accepted = true;
  ++run_.diag.ots_accepted;

  // Section 2.2.2: accumulate this visible frame for the bias.
  if (!run_.window_open) {
    open_window(q_z);
  } else {
    add_to_window(q_z);
    if (ns_to_s(run_.t_ns - run_.window_t0) >= setup_.config.paper.bias_max_window_s) {
      close_window();
      open_window(q_z);
    }
  }
  check_health();
}

// Opens a window at this frame: R_gyro starts at the OTS orientation; the information of the
// earlier windows, decayed by the bias random walk since, is the prior on db (mean 0 about the
// base b_base = the prior's mean).
void PaperFilter::open_window(const Quat& q_z) {
  if (run_.have_prior) {
    const double dt = ns_to_s(run_.t_ns - run_.prior_t);
    if (setup_.bias_psd > 0.0 && dt > 0.0) {
      const Eigen::LDLT<Mat3> ldlt(run_.prior_info);
      Mat3 cov = ldlt.solve(Mat3::Identity());
      cov.diagonal().array() += setup_.bias_psd * dt / setup_.ots_var;
      run_.prior_info = Eigen::LDLT<Mat3>(cov).solve(Mat3::Identity());
      detail::symmetrize(run_.prior_info);
      run_.prior_t = run_.t_ns;
    }
    run_.b_base = run_.prior_mean;
  } else {
    run_.b_base = run_.bias;
  }
  run_.sens = models::BiasSensitivity{};
  run_.sens.q_gyro = q_z;
  run_.A.setZero();
  run_.y.setZero();
  run_.D.setZero();
  run_.U.setZero();
  if (run_.have_prior) run_.A.bottomRightCorner<3, 3>() = run_.prior_info;
  run_.window_frames = 0;
  run_.window_t0 = run_.t_ns;
  run_.window_open = true;
}

// One visible frame: e_k = Log(R_gyro_k^T R_OTS_k) = [Phi_k J_k] (c, db) + noise; normal equations.
void PaperFilter::add_to_window(const Quat& q_z) {
  const Vec3 e = so3::log(run_.sens.q_gyro.conjugate() * q_z);
  Eigen::Matrix<double, 3, 6> M;
  M.leftCols<3>() = run_.sens.Phi;
  M.rightCols<3>() = run_.sens.J;
  const Mat6 MtM = M.transpose() * M;
  run_.A += MtM;
  run_.y.noalias() += M.transpose() * e;
  // The double sum D grows by the new diagonal term and the pairs with the earlier frames
  // (min(s_k, s_l) = s_l for l < k).
  const double s_k = ns_to_s(run_.t_ns - run_.window_t0);
  const Mat6 cross = M.transpose() * run_.U;
  run_.D.noalias() += s_k * MtM;
  run_.D += cross + cross.transpose();
  run_.U.noalias() += s_k * M;
  ++run_.window_frames;

  if (run_.carried_s + ns_to_s(run_.t_ns - run_.window_t0) < setup_.config.paper.bias_min_window_s) return;
  Vec6 x;
  Mat3 cov_ols;
  if (!solve_window(x, cov_ols)) return;
  run_.bias = run_.b_base + x.tail<3>();
  run_.bias_cov = setup_.ots_var * cov_ols;
  run_.bias_from_data = true;
}

// Least-squares solution (c, db) and the db block of its covariance (in units of setup_.ots_var):
// the sandwich A^-1 (A + q / sigma^2 D) A^-1 = A^-1 + q / sigma^2 A^-1 D A^-1.
// By blocks (A = [Acc Acb; Abc Abb], Acc = sum Phi^T Phi = n I up to rounding): the Schur
// complement Sb = Abb - Abc Acc^-1 Acb gives db = Sb^-1 (yb - Abc Acc^-1 yc), c = Acc^-1 (yc - Acb db),
// and A^-1 [0; I] = [-Acc^-1 Acb Sb^-1; Sb^-1].
bool PaperFilter::solve_window(Vec6& x, Mat3& cov_db_ols) const {
  detail::Cholesky3 chol_c, chol_s;
  if (!chol_c.compute(run_.A.topLeftCorner<3, 3>())) return false;
  const Mat3 Acb = run_.A.topRightCorner<3, 3>();
  const Mat3 AccInv_Acb = chol_c.solve<3>(Acb);
  Mat3 Sb = run_.A.bottomRightCorner<3, 3>() - Acb.transpose() * AccInv_Acb;
  detail::symmetrize(Sb);
  if (!chol_s.compute(Sb)) return false;
  const Vec3 yc = run_.y.head<3>();
  const Vec3 db = chol_s.solve(Vec3(run_.y.tail<3>() - AccInv_Acb.transpose() * yc));
  x.head<3>() = chol_c.solve(Vec3(yc - Acb * db));
  x.tail<3>() = db;
  const Mat3 SbInv = chol_s.solve<3>(Mat3::Identity());
  Eigen::Matrix<double, 6, 3> AiE;
  AiE.topRows<3>() = -AccInv_Acb * SbInv;
  AiE.bottomRows<3>() = SbInv;
  cov_db_ols = SbInv + (setup_.gyro_psd / setup_.ots_var) * (AiE.transpose() * run_.D * AiE);
  detail::symmetrize(cov_db_ols);
  return detail::all_finite(x) && detail::all_finite(cov_db_ols);
}

// Folds the window into the prior: the marginal information about db (the Schur complement of
// the intercept block) and the bias it points to.
void PaperFilter::close_window() {
  run_.window_open = false;
  run_.carried_s += ns_to_s(run_.t_ns - run_.window_t0);
  if (run_.window_frames < 2) return;
  Vec6 x;
  Mat3 cov_ols;
  if (!solve_window(x, cov_ols)) return;
  const Eigen::LDLT<Mat3> ldlt(cov_ols);
  if (ldlt.info() != Eigen::Success) return;
  run_.prior_info = ldlt.solve(Mat3::Identity());
  detail::symmetrize(run_.prior_info);
  run_.prior_mean = run_.b_base + x.tail<3>();
  run_.prior_t = run_.t_ns;
  run_.have_prior = true;
}

double PaperFilter::accumulated_s() const {
  return run_.carried_s + (run_.window_open ? ns_to_s(run_.t_ns - run_.window_t0) : 0.0);
}

void PaperFilter::check_health() {
  if (detail::all_finite(run_.theta) && detail::all_finite(run_.P) && detail::all_finite(run_.bias)) return;
  run_.diag.healthy = false;
  ++run_.diag.numerical_repairs;
  run_.initialised = false;  // the next visible OTS frame starts over
  run_.window_open = false;
}

FilterEstimate PaperFilter::estimate() const {
  FilterEstimate est;
  est.t_ns = run_.t_ns;
  est.p_OM_O = run_.p_OM_O;
  est.gyro_bias_I2 = run_.bias;
  est.cov_gyro_bias = run_.bias_cov;
  if (!run_.initialised) return est;
  est.initialised = true;
  est.q_OM = Quat(rotation_at(run_.theta)).normalized();
  // dtheta_O = E d(theta), E = C_ref^-1 (models::euler_zyx_to_fixed_omega).
  const Mat3& E = e_at(run_.theta);
  est.cov_theta_O = E * run_.P * E.transpose();
  est.p_OT_O = detail::tip_position(est.q_OM, run_.p_OM_O, setup_.calib.p_MT_M);
  return est;
}

}  // namespace otsimu
