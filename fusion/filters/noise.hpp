#pragma once
// The one home of the filters' noise figures: sensor parameters in Kalibr's names and units, and
// the formulas that turn them into continuous and discrete process noise Q and measurement noise R.
//
//   gyro white noise, density sigma_g [rad/s/sqrt(Hz)]:
//       continuous PSD            Qc_theta = sigma_g^2                [rad^2/s]
//       discrete, over dt         Q_theta  = sigma_g^2 * dt           [rad^2]   (angle random walk)
//       one sample's sigma        sigma_g / sqrt(dt)                  [rad/s]
//   in motion a real gyro errs more (scale-factor noise, non-linearity, g-sensitivity): the white
//       density grows with the rate, Qc_theta(omega) = sigma_g^2 + (kappa |omega|)^2, kappa [sqrt(s)]
//   gyro bias random walk, sigma_bw [rad/s^2/sqrt(Hz)]:
//       Qc_bias = sigma_bw^2 [rad^2/s^3],   Q_bias = sigma_bw^2 * dt  [(rad/s)^2]
//   gyro scale-factor random walk, sigma_sw [1/sqrt(s)]:
//       Qc_scale = sigma_sw^2 [1/s],        Q_scale = sigma_sw^2 * dt [-]
//   accelerometer white noise sigma_a [m/s^2/sqrt(Hz)]: one sample's sigma = sigma_a / sqrt(dt)
//   accelerometer bias random walk sigma_ba [m/s^3/sqrt(Hz)]: Q_accel_bias = sigma_ba^2 * dt
//   OTS orientation: R_theta = diag(sigma_ots^2) per axis, or a full 3x3 covariance (O frame);
//       in motion (exposure time, blur) R_theta(omega) = R_theta + (k |omega|)^2 I, k [s]
//   OTS position:    R_p = sigma_p^2 * I
//
// Every derived variance is multiplied by its tuning scale (1 = as derived), so a tuner can move
// one knob without re-deriving the others.
#include <optional>

#include "fusion/name_value.hpp"
#include "fusion/types.hpp"

namespace otsimu {

struct NoiseTuning {
  double gyro_noise_scale = 1.0;        // multiplies sigma_g^2
  double gyro_bias_rw_scale = 1.0;      // multiplies sigma_bw^2
  double gyro_scale_rw_scale = 1.0;     // multiplies sigma_sw^2
  double accel_noise_scale = 1.0;       // multiplies sigma_a^2
  double accel_bias_rw_scale = 1.0;     // multiplies sigma_ba^2
  double ots_orientation_scale = 1.0;   // multiplies R_theta
  double ots_position_scale = 1.0;      // multiplies R_p

  // The YAML keys (`tuning:` of a filter, tuned.yaml), in this order; a variance multiplier is > 0.
  template <typename Archive>
  void Serialize(Archive* a) {
    const Range scale = Range::positive();
    a->Visit(OTSIMU_NVP(gyro_noise_scale).in(scale));
    a->Visit(OTSIMU_NVP(gyro_bias_rw_scale).in(scale));
    a->Visit(OTSIMU_NVP(gyro_scale_rw_scale).in(scale));
    a->Visit(OTSIMU_NVP(accel_noise_scale).in(scale));
    a->Visit(OTSIMU_NVP(accel_bias_rw_scale).in(scale));
    a->Visit(OTSIMU_NVP(ots_orientation_scale).in(scale));
    a->Visit(OTSIMU_NVP(ots_position_scale).in(scale));
  }
};

// Defaults: the paper's hardware (EBIMU-9DOFV2 gyro 0.05 deg/s at 100 Hz, i.e. 0.005 deg/s/sqrt(Hz);
// NDI Polaris Vicra 0.12 deg / 0.25 mm RMS, taken per axis). The random walks and the accelerometer
// density are not in the paper: they are plausible consumer-MEMS figures (~200 ug/sqrt(Hz)); set
// them from an Allan deviation of the real sensor.
struct NoiseParams {
  double gyroscope_noise_density = 0.005 * kRadPerDeg;  // [rad/s/sqrt(Hz)]
  double gyroscope_random_walk = 1.0e-5;                // [rad/s^2/sqrt(Hz)]
  // kappa in Qc_theta(omega) = sigma_g^2 + (kappa |omega|)^2 [sqrt(s)]; 0: none (the paper's rig).
  double gyroscope_noise_per_rad_s = 0.0;
  double gyroscope_scale_random_walk = 0.0;             // [1/sqrt(s)] (eskf scale states)
  double accelerometer_noise_density = 2.0e-3;          // [m/s^2/sqrt(Hz)]
  double accelerometer_random_walk = 3.0e-3;            // [m/s^3/sqrt(Hz)]
  double ots_orientation_sigma_rad = 0.12 * kRadPerDeg;  // per axis, O frame [rad]
  std::optional<Mat3> ots_orientation_cov_rad2;          // when set, replaces the per-axis sigma
  // Growth of the OTS orientation noise with the marker's angular speed, k in
  // sigma(omega)^2 = sigma^2 + (k |omega|)^2 per axis [rad per rad/s = s]; 0: none (the paper's rig).
  double ots_orientation_sigma_per_rad_s = 0.0;
  double ots_position_sigma_m = 0.25e-3;                 // per axis [m]
  NoiseTuning tuning;

  // Throws std::invalid_argument naming the offending field and value (negative, non-finite, a
  // covariance that is not symmetric positive definite, a non-positive scale).
  void validate() const;
};

struct ContinuousNoise {
  double gyro_white_psd = 0.0;    // sigma_g^2 [rad^2/s]
  double gyro_rate_psd = 0.0;     // kappa^2 [s]: adds kappa^2 |omega|^2 to gyro_white_psd
  double gyro_bias_psd = 0.0;     // sigma_bw^2 [rad^2/s^3]
  double gyro_scale_psd = 0.0;    // sigma_sw^2 [1/s]
  double accel_white_psd = 0.0;   // sigma_a^2 [m^2/s^3]
  double accel_bias_psd = 0.0;    // sigma_ba^2 [m^2/s^5]
};

struct DiscreteNoise {
  double dt_s = 0.0;
  Mat3 Q_theta = Mat3::Zero();       // sigma_g^2 dt I [rad^2]
  Mat3 Q_bias = Mat3::Zero();        // sigma_bw^2 dt I [(rad/s)^2]
  Mat3 Q_scale = Mat3::Zero();       // sigma_sw^2 dt I
  Mat3 Q_accel_bias = Mat3::Zero();  // sigma_ba^2 dt I [(m/s^2)^2]
  double gyro_sample_sigma = 0.0;    // sigma_g / sqrt(dt) [rad/s]
  double accel_sample_sigma = 0.0;   // sigma_a / sqrt(dt) [m/s^2]
};

// Continuous figures, tuning applied.
ContinuousNoise continuous_noise(const NoiseParams& p);
// Discretised over dt_s (> 0) by the formulas above.
DiscreteNoise discrete_noise(const NoiseParams& p, double dt_s);
// R for an OTS orientation measurement in the O frame [rad^2], tuning applied.
Mat3 ots_orientation_covariance(const NoiseParams& p);
// R for an OTS position measurement [m^2], tuning applied.
Mat3 ots_position_covariance(const NoiseParams& p);

}  // namespace otsimu
