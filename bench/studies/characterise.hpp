#pragma once
// `otsimu characterise`, the library part: the simulator's sensor models fitted to a recording
// (read as `otsimu replay` reads it, replay.hpp), written as a scenario fragment that a twin
// scenario `include:`s, each figure with its 1-sigma uncertainty. No printing.
//
// What is fitted, from which part of the recording, into which scenario key:
//   start-up rest (--rest S | auto), IMU2:
//     Allan deviation per axis (fusion/characterisation/allan.hpp, as `otsimu allan`):
//       imu2.gyroscope_noise_density, imu2.accelerometer_noise_density   white noise N, RMS of the axes
//       imu2.gyroscope_random_walk, imu2.accelerometer_random_walk      K, only when the curve shows it
//       imu2.gyro.bias_instability_deg_s / _tau_s                        a Gauss-Markov bias from the
//           curve's minimum less what N and K give there (sigma_A,max = 0.6174 sigma at tau = 1.8926 T),
//           only when the minimum is inside the curve and 1.5x above N and K's variance there
//     the mean rate: imu2.gyro.turn_on_bias_deg_s (turn_on_bias_sigma_deg_s: 0, it is measured)
//     the OTS at rest: the frames' spread (JSON and a comment: the pose model has one sigma, from motion)
//   the visible motion after the rest (real_rig.hpp's calibrate_from_motion, as replay does):
//       imu2.clock_offset_ms       the IMU-OTS offset (the filters' convention = the simulator's:
//                                  a reading averages the interval ending at its stamp)
//       calibration.mounting_error_deg   Log(R_MI2_est R_MI2_given^T): the filters of a scenario are
//                                  given Exp(-error) R_MI2, as the real ones were given --calibration's
//       imu2.gyro.scale_factor     diag(U^-1) - 1 (scale_factor_sigma: 0); these two also when the
//                                  replays cannot apply them but a component is beyond 3 sigma; the non-orthogonality
//                                  (U^-1's off-diagonal) has no fixed-value key: JSON and a comment
//       imu2.gyro.bias_instability_deg_s / _tau_s   when the motion resolves them: a Gauss-Markov
//                                  bias from the structure function of the gyro-OTS disagreement
//                                  (disagreement.hpp), which also gives the white noise in motion
//                                  (JSON and a comment: the fragment's density is the rest's)
//       imu2.gyro.bias_step_deg_s / _time_s   the bias in motion less the rest's, at the rest's
//                                  end, when beyond the 99 % point of chi-square(3) (a change since
//                                  start-up; its sigma from the disagreement and five parts' scatter)
//       ots.correlated_noise_deg / _tau_s   the OTS's time-correlated error, when resolved
//       ots.model: pose, ots.orientation_noise_deg, ots.motion_noise_per_deg_s
//                                  sigma(w) = sigma0 (1 + c |w|) through the speed bins of the
//                                  motion residuals (characterise.hpp's fit_ots_noise_growth)
//   the stamps:
//       imu2.rate_hz, ots.rate_hz  (with --ots-rate: that rate, as replay thins the stream; the IMU's
//                                  the nearest the simulator samples, a whole number of its 1 ms steps)
//       occlusion.dropout_probability   frames missing during movement (the `movement` column, else
//                                  the gyro above 0.1 rad/s)
// A figure that cannot be observed in the recording (too short a rest for K, no rotation for the
// mounting, an offset at the search limit or too uncertain) is left out of the fragment with a
// warning (the scenario's default stays); one beyond its key's range throws.
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "bench/io/json.hpp"
#include "bench/report/allan_report.hpp"
#include "bench/scenario/scenario.hpp"
#include "bench/studies/real_rig.hpp"
#include "bench/studies/replay.hpp"
#include "fusion/characterisation/characterise.hpp"
#include "fusion/characterisation/disagreement.hpp"

namespace otsimu::bench {

struct CharacteriseSettings {
  std::optional<double> rest_s;       // start-up rest from the recording's origin [s]; nullopt: found in the data
  std::optional<double> ots_rate_hz;  // thin the optical stream to this rate first (replay's --ots-rate)
  Quat q_MI2 = Quat::Identity();      // the R_MI2 the filters were given (--calibration)
  std::string calibration_source = "identity (no --calibration)";
  MotionCalibrationSettings motion;   // the motion calibration, as replay's
  double offset_curve_half_width_s = 0.01;  // the cost curve around the estimate, for the figure
  int offset_curve_points = 81;
  // The testbed's physics step (models/: MuJoCo's timestep): the simulated IMU samples its truth,
  // so imu2.rate_hz is written as the nearest rate whose period is a whole number of steps.
  double truth_step_s = 1e-3;
  characterisation::DisagreementOptions disagreement;  // the gyro and the OTS in motion
};

// One fitted figure: its scenario key (dotted), value and 1 sigma in the key's unit, and whether
// the fragment has it (else `note` says why not).
struct FittedFigure {
  std::string key;
  std::vector<double> value, sigma;  // one entry, or three for a vector key
  std::string unit;
  bool written = false;
  std::string note;
};

struct Characterisation {
  std::string source;  // the recording's file
  double rest_s = 0.0;
  std::string rest_source;
  std::string calibration_source;
  AllanStudy allan;    // IMU2 at rest, gyro then accelerometer
  std::vector<characterisation::AllanFitUncertainty> allan_sigma;  // per channel of `allan`
  characterisation::RateEstimate imu_rate, ots_rate;
  characterisation::DropoutEstimate dropouts;
  std::string movement_source;
  std::optional<double> ots_rest_sigma_rad;  // the OTS spread over the rest, per axis
  std::size_t ots_rest_frames = 0;
  Vec3 rest_bias_sigma_rad_s = Vec3::Zero();  // 1 sigma of the rest's mean gyro rate
  double accel_bias_along_gravity_m_s2 = 0.0, accel_bias_along_gravity_sigma_m_s2 = 0.0;
  MotionCalibrationResult motion;
  double rms_rate_rad_s = 0.0;  // IMU2 after the rest, less the rest's bias
  characterisation::StillNoise ots_still;  // frame to frame over the rest (the line's point at zero speed)
  std::optional<characterisation::OtsNoiseGrowth> ots_growth;
  std::optional<characterisation::DisagreementFit> disagreement;  // the gyro and the OTS in motion
  bool rest_rules_out_gyro_bias = false;  // its Gauss-Markov gyro term is more than the rest's Allan curve allows
  // The gyro's white noise from its own samples (no OTS), over the rest and over the movement:
  // in motion an upper bound of the sensor's (characterisation::gyro_high_frequency_noise).
  characterisation::HighFrequencyNoise gyro_hf_rest, gyro_hf_motion;
  // The white density the disagreement's gyro term may be the sensor's at most: the rest's Allan
  // figure times the ratio of the motion's high-frequency figure (largest axis) to the rest's
  // (mean); 0 when either is missing.
  double gyro_hf_bound_density = 0.0;
  // A bias that follows the specific force (fit_g_sensitivity over the visible motion); the IMU
  // model has no such term, so it is reported, never written.
  std::optional<characterisation::GSensitivityFit> g_sensitivity;
  std::vector<std::pair<double, double>> offset_cost;  // (offset [s], RMS residual [rad])

  // The fragment's values (the scenario structs; only the keys of `figures` that are written).
  sensors::ImuParams imu2;
  OtsSpec ots;
  OcclusionSpec occlusion;
  CalibrationSpec calibration;
  std::vector<FittedFigure> figures;
  std::vector<std::string> warnings;
};

// A g-sensitivity matrix [rad/s per m/s^2] as deg/s per g, row-major (rows: gyro axes).
std::vector<double> deg_s_per_g_row_major(const Mat3& K_rad_s_per_m_s2);

// Fits everything above. Throws std::invalid_argument naming the cause (a rest too short for the
// Allan deviation, data in the wrong units (check_rest_units), a fitted value beyond its key's range).
Characterisation characterise(const Recording& recording, const CharacteriseSettings& settings, const std::string& source);

// The fragment, characterise.json, the figure and the table: bench/report/characterise_report.hpp.

}  // namespace otsimu::bench
