#include "fusion/filters/gyro_filter.hpp"

#include "fusion/filters/models.hpp"

namespace otsimu {

GyroFilter::GyroFilter(const FilterConfig& config, const FusionCalibration& calibration)
    : config_(config), calib_(calibration) {
  config_.validate();
  R_MI2_ = calib_.q_MI2.normalized().toRotationMatrix();
  R_ots_ = ots_orientation_covariance(config_.noise);
  const ContinuousNoise c = continuous_noise(config_.noise);
  gyro_psd_ = c.gyro_white_psd;
  gyro_rate_psd_ = c.gyro_rate_psd;
  bias_psd_ = c.gyro_bias_psd;
  reset();
}

void GyroFilter::reset() {
  imu_guards_.reset();
  ots_guard_.reset();
  have_time_ = initialised_ = have_rate_ = false;
  last_rate_I2_.setZero();
  t_ns_ = 0;
  q_OM_.setIdentity();
  P_.setZero();
  const double sb = config_.initial_gyro_bias_sigma_rad_s;
  P_.bottomRightCorner<3, 3>() = Mat3::Identity() * (sb * sb);
  have_position_ = false;
  p_OM_O_.setZero();
  diag_ = FilterDiagnostics{};
}

void GyroFilter::predict(const ImuSample& imu) {
  if (!detail::is_finite(imu)) {
    ++diag_.numerical_repairs;
    return;
  }
  if (!imu_guards_.accept(imu, diag_)) return;
  if (imu.imu == ImuId::I1) return;
  last_rate_I2_ = imu.gyro_rad_s;
  have_rate_ = true;
  if (!have_time_) {
    have_time_ = true;
    t_ns_ = imu.t_ns;
    return;
  }
  if (imu.t_ns <= t_ns_) return;
  const double dt = ns_to_s(imu.t_ns - t_ns_);
  t_ns_ = imu.t_ns;
  if (!initialised_) return;
  // The SO(3) form of Eq. (5) with the start-up bias: R_OM' = R_OM Exp(R_MI2 (omega_I2 - b0) dt).
  const Vec3 omega = imu.gyro_rad_s - calib_.gyro_bias_I2;
  const models::RotationStep step = models::rotate_by_body_rate(q_OM_, R_MI2_, omega, dt);
  q_OM_ = step.q_OM;
  // The bias is not estimated, but its error drives the orientation error: same F as the eskf.
  // B = A J_omega_bias(s = 0) = -A (models::J_omega_bias), without the product by -I.
  const Mat3 B = -step.A;
  detail::propagate_error_covariance<6>(P_, B, (gyro_psd_ + gyro_rate_psd_ * omega.squaredNorm()) * dt, bias_psd_ * dt, 0.0, P_);
  ++diag_.predictions;
  if (!q_OM_.coeffs().allFinite() || !P_.allFinite()) {
    diag_.healthy = false;
    ++diag_.numerical_repairs;
    initialised_ = false;
  }
}

void GyroFilter::update(const OtsSample& ots) {
  if (!ots_guard_.accept(ots.t_ns, diag_)) return;
  diag_.last_update_accepted = false;
  if (!ots.visible) {
    ++diag_.ots_occluded;
    return;
  }
  if (!detail::is_usable(ots)) {
    ++diag_.numerical_repairs;
    return;
  }
  if (!have_time_) {
    have_time_ = true;
    t_ns_ = ots.t_ns;
  }
  have_position_ = true;
  p_OM_O_ = ots.p_OM_O;
  // The OTS frame replaces the orientation; the bias (and its uncertainty) stay. The estimate is
  // then the frame's own: its time becomes the filter's when it is newer than the last IMU2
  // sample (the next sample integrates only from it), and a frame older than that sample is
  // carried forward to it with the newest rate (this filter keeps no history to re-propagate).
  q_OM_ = ots.q_OM.normalized();
  if (ots.t_ns >= t_ns_) {
    t_ns_ = ots.t_ns;
  } else if (have_rate_) {
    q_OM_ = models::rotate_by_body_rate(q_OM_, R_MI2_, last_rate_I2_ - calib_.gyro_bias_I2, ns_to_s(t_ns_ - ots.t_ns)).q_OM;
  }
  P_.topLeftCorner<3, 3>() = R_ots_;
  P_.topRightCorner<3, 3>().setZero();
  P_.bottomLeftCorner<3, 3>().setZero();
  initialised_ = true;
  diag_.last_update_accepted = true;
  ++diag_.ots_accepted;
}

FilterEstimate GyroFilter::estimate() const {
  FilterEstimate est;
  est.t_ns = t_ns_;
  est.p_OM_O = p_OM_O_;
  est.gyro_bias_I2 = calib_.gyro_bias_I2;
  est.cov_gyro_bias = P_.bottomRightCorner<3, 3>();
  if (!initialised_) return est;
  est.initialised = true;
  est.q_OM = q_OM_;
  est.cov_theta_O = P_.topLeftCorner<3, 3>();
  est.p_OT_O = detail::tip_position(q_OM_, p_OM_O_, calib_.p_MT_M);
  return est;
}

}  // namespace otsimu
