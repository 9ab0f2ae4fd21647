#pragma once
// Calibration from visible motion: what a real IMU + OTS rig gets wrong that the static
// calibration of Eq. (1)-(2) cannot see, estimated from the stretches where both sensors run.
//
//  1. Temporal: the IMU-OTS clock offset delta. Convention (OpenVINS's t_imu = t_cam + t_d): a
//     motion the OTS stamps at t appears in the IMU stream at t + delta, so delta > 0 means the
//     gyro lags the optical stream, and the IMU stamps are corrected by t_imu - delta.
//  2. Spatial and gyro intrinsics: the 3x3 map G from the measured IMU2 rate to the marker's
//     body rate, omega_M = G (omega_meas - b). Split by the polar decomposition G = R U into a
//     rotation R (= R_MI2, the mounting) and a symmetric positive-definite U (the inverse of the
//     gyro's scale / non-orthogonality matrix, Kalibr's and OpenVINS's "IMU intrinsics" up to the
//     part of the non-orthogonality a rotation absorbs). Corrected rates U omega_meas in the
//     frame R_MI2 = R then feed any filter unchanged.
//  3. The OTS orientation noise in motion: the residual of the OTS orientation increments against
//     gyro propagation over the same intervals, with its growth with angular speed.
//
// Measurement model (all three): consecutive visible OTS frames k, k+1 give the increment
//   y_k = Log(R_OM(t_k)^T R_OM(t_{k+1}))              (marker frame)
// and the gyro, integrated over the same instants on the IMU clock with the filters' convention
// (a sample's rate holds over the interval ending at its stamp),
//   g_k(delta) = integral_{t_k + delta}^{t_{k+1} + delta} omega_meas dt,
// so that to first order y_k = G g_k - G b dt_k + (n_{k+1} - n_k) + gyro noise. For fixed delta
// that is linear in (G, c = -G b): three least-squares problems sharing one 4x4 normal matrix.
// The offset minimises the residual sum of squares SSR(delta) (grid search, then a parabola).
#include <cstddef>
#include <span>
#include <utility>
#include <vector>

#include "fusion/types.hpp"

namespace otsimu::calib {

// One orientation increment between two consecutive visible OTS frames.
struct OrientationIncrement {
  TimeNs t0_ns = 0, t1_ns = 0;  // OTS exposure stamps
  Quat q0_OM, q1_OM;            // the two frames
  Vec3 dtheta_M = Vec3::Zero();  // Log(R0^T R1), marker frame [rad]
};

// Increments between consecutive frames of `frames` (visible ones, time order) no more than
// max_gap_ns apart, both inside one of `spans` (or anywhere when spans is empty).
std::vector<OrientationIncrement> orientation_increments(std::span<const OtsSample> frames, TimeNs max_gap_ns,
                                                         std::span<const std::pair<TimeNs, TimeNs>> spans = {});

// The gyro integral of one IMU's samples on their own clock.
class GyroIntegral {
 public:
  // t_ns strictly increasing; rate[i] holds over (t_ns[i-1], t_ns[i]].
  GyroIntegral(std::vector<TimeNs> t_ns, std::vector<Vec3> rate);
  // integral of the rate over [a, b] (a <= b); false when [a, b] is not inside the samples.
  bool integral(TimeNs a_ns, TimeNs b_ns, Vec3& out) const;
  // The rotation the rate turns through over [a, b]: the ordered product of Exp(G (w_i - b) h_i)
  // over the pieces (body frame after G); false outside the samples.
  bool rotation(TimeNs a_ns, TimeNs b_ns, const Mat3& G, const Vec3& bias, Quat& out) const;
  TimeNs front_ns() const { return t_.front(); }
  TimeNs back_ns() const { return t_.back(); }
  std::size_t size() const { return t_.size(); }

 private:
  Vec3 cumulative(TimeNs t) const;  // t inside [t_.front(), t_.back()]
  std::vector<TimeNs> t_;
  std::vector<Vec3> rate_;
  std::vector<Vec3> cum_;  // integral from t_.front() to t_[i]
};

struct MotionCalibrationOptions {
  double max_offset_s = 0.1;      // the offset is searched in [-max, +max]
  double coarse_step_s = 1e-3;    // grid step of the coarse search
  double fine_step_s = 5e-5;      // grid step around the coarse minimum
  int segments = 5;               // contiguous blocks for the offset's spread (jackknife-like)
  // Rotation the data must hold for G to be observable: the smallest singular value of the stacked
  // increments' integrals, as an RMS rate over the data [rad/s]. Below it G is reported but not
  // applied (a translation-only trial).
  double min_excitation_rad_s = 0.1;
  // The estimated G must be this close to a rotation (| singular value - 1 |) to be believed, and
  // known this well (1 sigma of its rotation angles and of its scale entries) to be applied.
  double max_scale_error = 0.05;
  double max_rotation_sigma_rad = 0.05 * kRadPerDeg;
  double max_scale_sigma = 1e-3;
  int speed_bins = 8;             // for the OTS noise's growth with angular speed
  // Increments slower than this are "at rest" for the OTS noise: reported apart, not in the fit.
  double min_moving_rate_rad_s = 0.05;
};

struct TimeOffsetEstimate {
  double offset_s = 0.0;   // delta (see the convention above)
  double sigma_s = 0.0;    // 1 sigma: the larger of the curvature's and the segments' figure
  double sigma_curvature_s = 0.0;  // from SSR''(delta) and the residual variance
  double sigma_segments_s = 0.0;   // spread of the per-segment minima / sqrt(segments)
  std::vector<double> segment_offsets_s;
  double rms_residual_rad = 0.0;   // per axis, at the offset
  std::size_t increments = 0;
  bool at_search_limit = false;    // the minimum lies at +-max_offset_s: not trustworthy
};

struct GyroMapEstimate {
  Mat3 G = Mat3::Identity();       // omega_M = G (omega_meas - b)
  Quat q_MI2 = Quat::Identity();   // R of G = R U
  Mat3 U = Mat3::Identity();       // symmetric: the gyro's scale / non-orthogonality correction
  Vec3 bias = Vec3::Zero();        // b, measured-rate units [rad/s]
  // 1 sigma of the rotation's angles about the marker axes [rad], of U's diagonal (scale) and of
  // its off-diagonal (non-orthogonality) entries xy, xz, yz.
  Vec3 rotation_sigma_rad = Vec3::Zero();
  Vec3 scale_sigma = Vec3::Zero();
  Vec3 nonorthogonality_sigma = Vec3::Zero();
  double rms_residual_rad = 0.0;   // per axis
  double excitation_rad_s = 0.0;   // see MotionCalibrationOptions::min_excitation_rad_s
  std::size_t increments = 0;
  bool observable = false;         // excitation enough, G near a rotation and known well enough
  // Scale errors U's diagonal - 1, and its off-diagonal entries (xy, xz, yz) [-].
  Vec3 scale_error() const { return U.diagonal() - Vec3::Ones(); }
  Vec3 nonorthogonality() const { return Vec3(U(0, 1), U(0, 2), U(1, 2)); }
};

struct OtsNoiseEstimate {
  // sigma(omega)^2 = sigma0^2 + (k |omega|)^2, per axis, fitted to the moving increments (at rest
  // the OTS is often better: rest_sigma_rad).
  double sigma0_rad = 0.0;
  double sigma0_sigma_rad = 0.0;   // its 1 sigma
  double slope_s = 0.0;            // k [rad per rad/s = s]
  double slope_sigma_s = 0.0;
  bool speed_dependent = false;    // the slope is more than 3 sigma above zero
  // Moving increments whose residual lies beyond the 99.99 % point of the fitted model (1e-4 for
  // Gaussian noise; more: outliers or heavy tails a Kalman filter's gate will meet).
  double tail_fraction = 0.0;
  // The gyro's share of the residual, from its growth with the interval: a white density at rest
  // speed and its growth with the rate, q(omega) = density^2 + (kappa |omega|)^2 [rad^2/s].
  double gyro_noise_density = 0.0;   // [rad/s/sqrt(Hz)]
  double gyro_noise_per_rad_s = 0.0; // kappa [sqrt(s)]
  double rms_residual_rad = 0.0;   // per axis, all increments
  double rest_sigma_rad = 0.0;     // the OTS noise over the increments below min_moving_rate
  std::size_t increments = 0, rest_increments = 0, moving_increments = 0;
  struct Bin {
    double rate_rad_s = 0.0;       // RMS angular speed of the bin
    double sigma_rad = 0.0;        // the OTS noise that bin implies
    std::size_t n = 0;
    double gyro_density = 0.0;     // the gyro's error density there [rad/s/sqrt(Hz)]
    // (lag in frame intervals, per-axis residual sigma over it): how the disagreement grows
    std::vector<std::pair<int, double>> lag_sigma_rad;
  };
  std::vector<Bin> bins;
};

// The offset delta over the increments (G and c refitted at every trial offset).
TimeOffsetEstimate estimate_time_offset(const GyroIntegral& gyro, std::span<const OrientationIncrement> increments,
                                        const MotionCalibrationOptions& options = {});

// G and b at a given offset.
GyroMapEstimate estimate_gyro_map(const GyroIntegral& gyro, std::span<const OrientationIncrement> increments,
                                  double offset_s, const MotionCalibrationOptions& options = {});

// The OTS noise from the residuals Log(dR_gyro^T dR_ots) of the exact gyro composition with
// G and b over 1, 2, 4, 8 and 16 consecutive intervals: per axis E r^2 = 2 sigma(omega)^2 +
// q(omega) L dt separates the OTS's share (once per end) from the gyro's (growing with the
// interval; taken from the two longest lags), by robust (median) variances in speed bins. With too few contiguous pairs the gyro's
// share is its white noise (gyro_noise_density [rad/s/sqrt(Hz)]).
OtsNoiseEstimate estimate_ots_noise(const GyroIntegral& gyro, std::span<const OrientationIncrement> increments,
                                    double offset_s, const Mat3& G, const Vec3& bias, double gyro_noise_density,
                                    const MotionCalibrationOptions& options = {});

// Polar decomposition G = R U (R a rotation, U symmetric positive semi-definite).
void polar_decomposition(const Mat3& G, Mat3& R, Mat3& U);

}  // namespace otsimu::calib
