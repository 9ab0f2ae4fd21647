#include "fusion/filters/noise.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>

namespace otsimu {
namespace {

void require_non_negative(const char* name, double v) {
  if (!std::isfinite(v) || v < 0.0) {
    std::ostringstream msg;
    msg << "NoiseParams: " << name << " must be finite and >= 0, got " << v;
    throw std::invalid_argument(msg.str());
  }
}

void require_positive(const char* name, double v) {
  if (!std::isfinite(v) || v <= 0.0) {
    std::ostringstream msg;
    msg << "NoiseParams: " << name << " must be finite and > 0, got " << v;
    throw std::invalid_argument(msg.str());
  }
}

}  // namespace

void NoiseParams::validate() const {
  require_non_negative("gyroscope_noise_density", gyroscope_noise_density);
  require_non_negative("gyroscope_random_walk", gyroscope_random_walk);
  require_non_negative("gyroscope_scale_random_walk", gyroscope_scale_random_walk);
  require_non_negative("accelerometer_noise_density", accelerometer_noise_density);
  require_non_negative("accelerometer_random_walk", accelerometer_random_walk);
  require_positive("ots_position_sigma_m", ots_position_sigma_m);
  require_non_negative("ots_orientation_sigma_per_rad_s", ots_orientation_sigma_per_rad_s);
  require_non_negative("gyroscope_noise_per_rad_s", gyroscope_noise_per_rad_s);
  require_positive("tuning.gyro_noise_scale", tuning.gyro_noise_scale);
  require_positive("tuning.gyro_bias_rw_scale", tuning.gyro_bias_rw_scale);
  require_positive("tuning.gyro_scale_rw_scale", tuning.gyro_scale_rw_scale);
  require_positive("tuning.accel_noise_scale", tuning.accel_noise_scale);
  require_positive("tuning.accel_bias_rw_scale", tuning.accel_bias_rw_scale);
  require_positive("tuning.ots_orientation_scale", tuning.ots_orientation_scale);
  require_positive("tuning.ots_position_scale", tuning.ots_position_scale);
  if (ots_orientation_cov_rad2) {
    const Mat3& C = *ots_orientation_cov_rad2;
    const bool finite = C.allFinite();
    const bool symmetric = finite && (C - C.transpose()).cwiseAbs().maxCoeff() <= 1e-12 * C.cwiseAbs().maxCoeff();
    const bool pd = symmetric && Eigen::LLT<Mat3>(C).info() == Eigen::Success;
    if (!pd) {
      std::ostringstream msg;
      msg << "NoiseParams: ots_orientation_cov_rad2 must be symmetric positive definite, got [" << C.row(0)
          << "; " << C.row(1) << "; " << C.row(2) << "]";
      throw std::invalid_argument(msg.str());
    }
  } else {
    require_positive("ots_orientation_sigma_rad", ots_orientation_sigma_rad);
  }
}

ContinuousNoise continuous_noise(const NoiseParams& p) {
  ContinuousNoise c;
  c.gyro_white_psd = p.gyroscope_noise_density * p.gyroscope_noise_density * p.tuning.gyro_noise_scale;
  c.gyro_rate_psd = p.gyroscope_noise_per_rad_s * p.gyroscope_noise_per_rad_s * p.tuning.gyro_noise_scale;
  c.gyro_bias_psd = p.gyroscope_random_walk * p.gyroscope_random_walk * p.tuning.gyro_bias_rw_scale;
  c.gyro_scale_psd =
      p.gyroscope_scale_random_walk * p.gyroscope_scale_random_walk * p.tuning.gyro_scale_rw_scale;
  c.accel_white_psd =
      p.accelerometer_noise_density * p.accelerometer_noise_density * p.tuning.accel_noise_scale;
  c.accel_bias_psd = p.accelerometer_random_walk * p.accelerometer_random_walk * p.tuning.accel_bias_rw_scale;
  return c;
}

DiscreteNoise discrete_noise(const NoiseParams& p, double dt_s) {
  if (!std::isfinite(dt_s) || dt_s <= 0.0) {
    std::ostringstream msg;
    msg << "discrete_noise: dt_s must be finite and > 0, got " << dt_s;
    throw std::invalid_argument(msg.str());
  }
  const ContinuousNoise c = continuous_noise(p);
  DiscreteNoise d;
  d.dt_s = dt_s;
  d.Q_theta = Mat3::Identity() * (c.gyro_white_psd * dt_s);
  d.Q_bias = Mat3::Identity() * (c.gyro_bias_psd * dt_s);
  d.Q_scale = Mat3::Identity() * (c.gyro_scale_psd * dt_s);
  d.Q_accel_bias = Mat3::Identity() * (c.accel_bias_psd * dt_s);
  d.gyro_sample_sigma = std::sqrt(c.gyro_white_psd / dt_s);
  d.accel_sample_sigma = std::sqrt(c.accel_white_psd / dt_s);
  return d;
}

Mat3 ots_orientation_covariance(const NoiseParams& p) {
  const Mat3 base = p.ots_orientation_cov_rad2
                        ? *p.ots_orientation_cov_rad2
                        : Mat3(Mat3::Identity() * (p.ots_orientation_sigma_rad * p.ots_orientation_sigma_rad));
  return base * p.tuning.ots_orientation_scale;
}

Mat3 ots_position_covariance(const NoiseParams& p) {
  return Mat3::Identity() * (p.ots_position_sigma_m * p.ots_position_sigma_m * p.tuning.ots_position_scale);
}

}  // namespace otsimu
