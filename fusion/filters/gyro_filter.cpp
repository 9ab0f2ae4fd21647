#include "fusion/filters/gyro_filter.hpp"

#include "fusion/filters/models.hpp"

namespace otsimu {

GyroFilter::GyroFilter(const FilterConfig& config, const FusionCalibration& calibration)
    : setup_(detail::filter_setup(config, calibration)) {
  reset();
}

void GyroFilter::reset() {
  run_ = Run{};
  const double sb = setup_.config.initial_gyro_bias_sigma_rad_s;
  run_.P.bottomRightCorner<3, 3>() = Mat3::Identity() * (sb * sb);
}

void GyroFilter::predict(const ImuSample& imu) {
  if (!detail::is_finite(imu)) {
    ++run_.diag.numerical_repairs;
    return;
  }
  if (!run_.imu_guards.accept(imu, run_.diag)) return;
  if (imu.imu == ImuId::I1) return;
  run_.last_rate_I2 = imu.gyro_rad_s;
  run_.have_rate = true;
  if (!run_.have_time) {
    run_.have_time = true;
    run_.t_ns = imu.t_ns;
    return;
  }
  if (imu.t_ns <= run_.t_ns) return;
  const double dt = ns_to_s(imu.t_ns - run_.t_ns);
  run_.t_ns = imu.t_ns;
  if (!run_.initialised) return;
  // The SO(3) form of Eq. (5) with the start-up bias: R_OM' = R_OM Exp(R_MI2 (omega_I2 - b0) dt).
  const Vec3 omega = imu.gyro_rad_s - setup_.calib.gyro_bias_I2;
  const models::RotationStep step = models::rotate_by_body_rate(run_.q_OM, setup_.R_MI2, omega, dt);
  run_.q_OM = step.q_OM;
  // The bias is not estimated, but its error drives the orientation error: same F as the eskf,
  // B = A J_omega_bias(s = 0) = -A. Its covariance stays c I (reset() makes it so, each step adds
  // q_bias I and no update touches it), so the blocks of detail::propagate_error_covariance reduce
  // to Ptr' = Ptr + c B and Ptt' = Ptt + X + X^T + c B B^T + q_theta I with X = B Ptr^T.
  const Mat3 B = -step.A;
  const double c = run_.P(3, 3);
  const Mat3 Ptr = run_.P.topRightCorner<3, 3>();
  const Mat3 X = B * Ptr.transpose();
  const Mat3 BBt = B * B.transpose();
  Mat3 Ptt = run_.P.topLeftCorner<3, 3>();
  const double q_theta = (setup_.gyro_psd + setup_.gyro_rate_psd * omega.squaredNorm()) * dt;
  for (int j = 0; j < 3; ++j)
    for (int i = j; i < 3; ++i) Ptt(i, j) = Ptt(j, i) = Ptt(i, j) + X(i, j) + X(j, i) + c * BBt(i, j) + (i == j ? q_theta : 0.0);
  run_.P.topLeftCorner<3, 3>() = Ptt;
  run_.P.topRightCorner<3, 3>() = Ptr + c * B;
  run_.P.bottomLeftCorner<3, 3>() = run_.P.topRightCorner<3, 3>().transpose();
  run_.P.bottomRightCorner<3, 3>().diagonal().array() += setup_.bias_psd * dt;
  ++run_.diag.predictions;
  if (!detail::all_finite(run_.q_OM.coeffs()) || !detail::all_finite(run_.P)) {
    run_.diag.healthy = false;
    ++run_.diag.numerical_repairs;
    run_.initialised = false;
  }
}

void GyroFilter::update(const OtsSample& ots) {
  if (!run_.ots_guard.accept(ots.t_ns, run_.diag)) return;
  run_.diag.last_update_accepted = false;
  if (!ots.visible) {
    ++run_.diag.ots_occluded;
    return;
  }
  if (!detail::is_usable(ots)) {
    ++run_.diag.numerical_repairs;
    return;
  }
  if (!run_.have_time) {
    run_.have_time = true;
    run_.t_ns = ots.t_ns;
  }
  run_.have_position = true;
  run_.p_OM_O = ots.p_OM_O;
  // The OTS frame replaces the orientation; the bias (and its uncertainty) stay. The estimate is
  // then the frame's own: its time becomes the filter's when it is newer than the last IMU2
  // sample (the next sample integrates only from it), and a frame older than that sample is
  // carried forward to it with the newest rate (this filter keeps no history to re-propagate).
  run_.q_OM = ots.q_OM.normalized();
  if (ots.t_ns >= run_.t_ns) {
    run_.t_ns = ots.t_ns;
  } else if (run_.have_rate) {
    run_.q_OM = models::rotate_by_body_rate(run_.q_OM, setup_.R_MI2, run_.last_rate_I2 - setup_.calib.gyro_bias_I2, ns_to_s(run_.t_ns - ots.t_ns)).q_OM;
  }
  run_.P.topLeftCorner<3, 3>() = setup_.R_ots;
  run_.P.topRightCorner<3, 3>().setZero();
  run_.P.bottomLeftCorner<3, 3>().setZero();
  run_.initialised = true;
  run_.diag.last_update_accepted = true;
  ++run_.diag.ots_accepted;
}

FilterEstimate GyroFilter::estimate() const {
  FilterEstimate est;
  est.t_ns = run_.t_ns;
  est.p_OM_O = run_.p_OM_O;
  est.gyro_bias_I2 = setup_.calib.gyro_bias_I2;
  est.cov_gyro_bias = run_.P.bottomRightCorner<3, 3>();
  if (!run_.initialised) return est;
  est.initialised = true;
  est.q_OM = run_.q_OM;
  est.cov_theta_O = run_.P.topLeftCorner<3, 3>();
  est.p_OT_O = detail::tip_position(run_.q_OM, run_.p_OM_O, setup_.calib.p_MT_M);
  return est;
}

}  // namespace otsimu
