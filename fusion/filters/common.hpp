#pragma once
// Small pieces every filter shares: what it derives from its configuration, per-stream timestamp
// guards, input checks, the tip.
#include <cmath>
#include <cstdint>
#include <limits>

#include <Eigen/Core>

#include "fusion/filter.hpp"
#include "fusion/filters/config.hpp"
#include "fusion/filters/noise.hpp"
#include "fusion/types.hpp"

namespace otsimu::detail {

// What every filter derives from its configuration at construction (each filter's Setup extends it).
struct FilterSetup {
  FilterConfig config;
  FusionCalibration calib;
  Mat3 R_MI2;  // IMU2 to marker, from calib.q_MI2
  Mat3 R_ots;  // the OTS orientation covariance of config.noise [rad^2]
  double gyro_psd = 0.0, gyro_rate_psd = 0.0, bias_psd = 0.0, scale_psd = 0.0, accel_psd = 0.0;
};

// Validates the configuration (std::invalid_argument) and derives the shared part.
inline FilterSetup filter_setup(const FilterConfig& config, const FusionCalibration& calibration) {
  config.validate();
  FilterSetup s;
  s.config = config;
  s.calib = calibration;
  s.R_MI2 = calibration.q_MI2.normalized().toRotationMatrix();
  s.R_ots = ots_orientation_covariance(config.noise);
  const ContinuousNoise c = continuous_noise(config.noise);
  s.gyro_psd = c.gyro_white_psd;
  s.gyro_rate_psd = c.gyro_rate_psd;
  s.bias_psd = c.gyro_bias_psd;
  s.scale_psd = c.gyro_scale_psd;
  s.accel_psd = c.accel_white_psd;
  return s;
}

// Rejects a timestamp equal to (duplicate) or older than (out of order) the last accepted one of
// the same stream, and counts it; never fatal.
class TimestampGuard {
 public:
  // True when t_ns is newer than every accepted timestamp; else counts the rejection.
  bool accept(TimeNs t_ns, FilterDiagnostics& diag) {
    if (seen_ && t_ns == last_) {
      ++diag.rejected_duplicate;
      return false;
    }
    if (seen_ && t_ns < last_) {
      ++diag.rejected_out_of_order;
      return false;
    }
    seen_ = true;
    last_ = t_ns;
    return true;
  }
  void reset() { seen_ = false; last_ = std::numeric_limits<TimeNs>::min(); }
  bool seen() const { return seen_; }
  TimeNs last() const { return last_; }

 private:
  bool seen_ = false;
  TimeNs last_ = std::numeric_limits<TimeNs>::min();
};

inline bool is_finite(const ImuSample& s) { return s.gyro_rad_s.allFinite() && s.accel_m_s2.allFinite(); }

// A visible OTS frame the filters can use: finite, with a quaternion of sensible norm.
inline bool is_usable(const OtsSample& s) {
  const double n = s.q_OM.coeffs().norm();
  return s.q_OM.coeffs().allFinite() && s.p_OM_O.allFinite() && n > 0.5 && n < 2.0;
}

inline Vec3 tip_position(const Quat& q_OM, const Vec3& p_OM_O, const Vec3& p_MT_M) { return p_OM_O + q_OM * p_MT_M; }

// Every filter's IMU1/IMU2 split: one guard per stream.
struct ImuGuards {
  TimestampGuard i1, i2;
  bool accept(const ImuSample& s, FilterDiagnostics& diag) {
    return (s.imu == ImuId::I1 ? i1 : i2).accept(s.t_ns, diag);
  }
  void reset() {
    i1.reset();
    i2.reset();
  }
};

// Cholesky factor of a 3x3 symmetric positive definite matrix, S = L L^T, with solves written out:
// Eigen's generic triangular solve for a matrix right-hand side costs more than the whole update
// at this size.
class Cholesky3 {
 public:
  // False (and unusable) when S is not numerically positive definite or not finite.
  bool compute(const Eigen::Matrix3d& S) {
    const double d0 = S(0, 0);
    if (!(d0 > 0.0) || !std::isfinite(d0)) return ok_ = false;
    l00_ = std::sqrt(d0);
    l10_ = S(1, 0) / l00_;
    l20_ = S(2, 0) / l00_;
    const double d1 = S(1, 1) - l10_ * l10_;
    if (!(d1 > 0.0)) return ok_ = false;
    l11_ = std::sqrt(d1);
    l21_ = (S(2, 1) - l20_ * l10_) / l11_;
    const double d2 = S(2, 2) - l20_ * l20_ - l21_ * l21_;
    if (!(d2 > 0.0) || !std::isfinite(d2)) return ok_ = false;
    l22_ = std::sqrt(d2);
    i00_ = 1.0 / l00_;
    i11_ = 1.0 / l11_;
    i22_ = 1.0 / l22_;
    return ok_ = true;
  }
  bool ok() const { return ok_; }
  // x = S^-1 b.
  Eigen::Vector3d solve(const Eigen::Vector3d& b) const {
    const double y0 = b[0] * i00_;
    const double y1 = (b[1] - l10_ * y0) * i11_;
    const double y2 = (b[2] - l20_ * y0 - l21_ * y1) * i22_;
    const double x2 = y2 * i22_;
    const double x1 = (y1 - l21_ * x2) * i11_;
    const double x0 = (y0 - l10_ * x1 - l20_ * x2) * i00_;
    return Eigen::Vector3d(x0, x1, x2);
  }
  // X = S^-1 B, column by column.
  template <int C>
  Eigen::Matrix<double, 3, C> solve(const Eigen::Matrix<double, 3, C>& B) const {
    Eigen::Matrix<double, 3, C> X;
    for (int c = 0; c < C; ++c) X.col(c) = solve(Eigen::Vector3d(B.col(c)));
    return X;
  }

 private:
  bool ok_ = false;
  double l00_ = 1, l10_ = 0, l11_ = 1, l20_ = 0, l21_ = 0, l22_ = 1;
  double i00_ = 1, i11_ = 1, i22_ = 1;  // reciprocals of the diagonal
};

// M = (M + M^T) / 2 in place, pair by pair: the same values as 0.5 * (M + M.transpose())
// (addition commutes exactly) without that expression's temporary copy, in half the operations.
template <class Derived>
void symmetrize(Eigen::MatrixBase<Derived>& M) {
  for (Eigen::Index j = 0; j < M.cols(); ++j) {
    M(j, j) = 0.5 * (M(j, j) + M(j, j));
    for (Eigen::Index i = j + 1; i < M.rows(); ++i) M(i, j) = M(j, i) = 0.5 * (M(i, j) + M(j, i));
  }
}

// All entries finite (one reduction: a NaN or an infinity survives the sum).
template <class Derived>
bool all_finite(const Eigen::MatrixBase<Derived>& M) {
  return std::isfinite(M.sum());
}

// P' = F P F^T + Q for F = [I B; 0 I] (orientation error driven by the rate-error states through
// B, noise.hpp's Q = diag(q_theta I, q_bias I [, q_scale I])), by blocks with P = [Ptt Ptr; Prt Prr]:
//   Ptr' = Ptr + B Prr,  Ptt' = Ptt + B Prt + Ptr' B^T + q_theta I,  Prr' = Prr + diag(q_bias, q_scale).
// `out` may alias `P`.
template <int N>
void propagate_error_covariance(const Eigen::Matrix<double, N, N>& P, const Eigen::Matrix<double, 3, N - 3>& B,
                                double q_theta, double q_bias, double q_scale, Eigen::Matrix<double, N, N>& out) {
  constexpr int R = N - 3;
  const Eigen::Matrix<double, 3, R> Ptr_new = P.template topRightCorner<3, R>() + B * P.template bottomRightCorner<R, R>();
  Eigen::Matrix<double, 3, 3> Ptt_new =
      P.template topLeftCorner<3, 3>() + B * P.template topRightCorner<3, R>().transpose() + Ptr_new * B.transpose();
  symmetrize(Ptt_new);
  Ptt_new.diagonal().array() += q_theta;
  if (&out != &P) out.template bottomRightCorner<R, R>() = P.template bottomRightCorner<R, R>();
  out.template topLeftCorner<3, 3>() = Ptt_new;
  out.template topRightCorner<3, R>() = Ptr_new;
  out.template bottomLeftCorner<R, 3>() = Ptr_new.transpose();
  out.template block<3, 3>(3, 3).diagonal().array() += q_bias;
  if constexpr (N >= 9) out.template block<3, 3>(6, 6).diagonal().array() += q_scale;  // (N == 12: the mounting is constant)
}

}  // namespace otsimu::detail
