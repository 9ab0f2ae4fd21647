#pragma once
// Gyro dead reckoning, the previous study's approach that the paper improves on: from the last
// OTS pose, integrate IMU2's gyro with the bias measured at the start-up rest (never updated).
// While the marker is visible every OTS frame resets the orientation, so it follows the OTS.
// Its covariance grows from the OTS accuracy at the last frame through the start-up bias
// uncertainty and the gyro noise (the same error-state model as the eskf, without updates of the
// bias): while the marker is still, P_theta(t) = R_ots + t^2 R_OI2 P_b R_OI2^T + sigma_g^2 t I.
#include <string_view>

#include <Eigen/Core>

#include "fusion/filter.hpp"
#include "fusion/filters/common.hpp"
#include "fusion/filters/config.hpp"

namespace otsimu {

class GyroFilter final : public Filter {
 public:
  using Mat6 = Eigen::Matrix<double, 6, 6>;

  // Throws std::invalid_argument on a bad config (FilterConfig::validate).
  GyroFilter(const FilterConfig& config, const FusionCalibration& calibration);

  std::string_view name() const override { return "gyro"; }
  void predict(const ImuSample& imu) override;
  void update(const OtsSample& ots) override;
  FilterEstimate estimate() const override;
  const FilterDiagnostics& diagnostics() const override { return run_.diag; }

  // Covariance of (dtheta_O, db) [rad^2, (rad/s)^2].
  const Mat6& covariance() const { return run_.P; }
  void reset();

 private:
  // What the filter is, fixed at construction: its configuration and what derives from it.
  using Setup = detail::FilterSetup;

  // What a run changes; reset() starts a fresh one.
  struct Run {
    detail::ImuGuards imu_guards;
    detail::TimestampGuard ots_guard;
    bool have_time = false, initialised = false;
    TimeNs t_ns = 0;
    Quat q_OM = Quat::Identity();
    bool have_rate = false;
    Vec3 last_rate_I2 = Vec3::Zero();  // the newest IMU2 rate (a late frame is carried forward with it)
    Mat6 P = Mat6::Zero();
    bool have_position = false;
    Vec3 p_OM_O = Vec3::Zero();
    FilterDiagnostics diag;
  };

  const Setup setup_;
  Run run_;
};

}  // namespace otsimu
