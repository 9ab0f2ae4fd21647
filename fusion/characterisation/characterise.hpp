#pragma once
// The pure fits of `otsimu characterise` (bench/studies/characterise.hpp): the sensor models'
// parameters from a recording, each with its 1-sigma uncertainty, in the form the simulator's
// models take them (sim/sensors/imu_model.hpp, ots_model.hpp). No I/O.
//
//   fit_line                 y = a + b x by weighted least squares, with the parameters' covariance
//   allan_fit_uncertainty    1 sigma of the Allan fit's N and K (allan.hpp's fit_allan_noise)
//   fit_ots_noise_growth     the OTS pose model's sigma(w) = sigma0 (1 + c |w|) to speed bins
//   time_offset_cost         the motion calibration's residual against the trial IMU-OTS offset
//   stream_rate              a stream's frame rate from its stamps (missing frames allowed)
//   estimate_dropouts        the fraction of a stream's frames missing during movement
//   gyro_high_frequency_noise  the gyro's white noise from its own samples (no OTS), in any span
//   fit_g_sensitivity        a gyro bias that follows the specific force (K in rad/s per m/s^2), in motion
#include <cstddef>
#include <span>
#include <utility>
#include <vector>

#include "fusion/calibration/motion_calibration.hpp"
#include "fusion/characterisation/allan.hpp"
#include "fusion/types.hpp"

namespace otsimu::characterisation {

// y = a + b x minimising sum ((y_i - a - b x_i) / s_i)^2. The covariance is (J^T W J)^-1 times the
// reduced chi-square when that exceeds 1 (the scatter says the s_i were too small). Throws
// std::invalid_argument with fewer than 2 points, a non-positive or non-finite s_i, or all x equal.
struct LineFit {
  double a = 0.0, b = 0.0;
  double sigma_a = 0.0, sigma_b = 0.0, cov_ab = 0.0;
  double chi2_per_dof = 0.0;  // 0 with 2 points
  std::size_t points = 0;
};
LineFit fit_line(std::span<const double> x, std::span<const double> y, std::span<const double> s);

// The 1-sigma uncertainty of N and K of a fit_allan_noise result on the same curve and options:
// the weighted least squares' covariance of the fitted terms' coefficients (N^2, K^2, ...) on the
// points the fit used, scaled by the reduced chi-square when above 1 and by sqrt(2) for the
// overlapping estimator's correlated neighbours, propagated to N = sqrt(c_N). A term the fit set to
// 0 gets the 1-sigma bound of its coefficient instead (sigma = sqrt(sigma(c)): "below that").
struct AllanFitUncertainty {
  double white_density_sigma = 0.0;
  double random_walk_sigma = 0.0;
  bool random_walk_resolved = false;  // K > 0 and K > 2 sigma: the curve shows the slope +1/2
};
AllanFitUncertainty allan_fit_uncertainty(std::span<const AllanPoint> curve, const AllanNoiseFit& fit,
                                          const AllanFitOptions& options = {});

// The OTS noise per axis of a still marker's frames, from consecutive frames (no more than
// max_gap_ns apart): d = Log(R_k^T R_k+1) = n_k+1 - n_k has per-axis variance 2 sigma^2, taken
// robustly as the speed bins take it (motion_calibration.cpp): median |d|^2 / 2.366 (the median
// of a chi-square(3)). n = the differences used; sigma 0 with fewer than 10.
struct StillNoise {
  double sigma_rad = 0.0;
  std::size_t n = 0;
};
StillNoise still_frame_noise(std::span<const OtsSample> frames, TimeNs max_gap_ns);

// The OTS pose model (ots_model.hpp: the orientation noise per axis grows with the marker's
// angular speed as sigma(w) = sigma0 (1 + c |w|)) fitted to speed bins of the motion calibration
// (calib::OtsNoiseEstimate::Bin: per-axis sigma at an RMS speed, from n increments). The bins'
// uncertainties: sigma_i / sqrt(2 n_i) for a variance from n_i values, times 1.65 for the median
// estimator the bins use (its efficiency on Gaussian data is 37 %). `rest` (the still start,
// still_frame_noise) is one more point at zero speed, the same way (n >= 10 to count): the model's
// sigma0 is the noise at rest, and the moving bins alone leave it a long extrapolation. sigma0 = a
// and c = b / a of the line through them, with the covariance propagated.
struct OtsNoiseGrowth {
  double sigma0_rad = 0.0, sigma0_sigma_rad = 0.0;
  double growth_per_rad_s = 0.0, growth_sigma_per_rad_s = 0.0;  // c [1 / (rad/s)]
  LineFit line;                                                 // sigma [rad] against |w| [rad/s]
  std::vector<double> rate_rad_s, sigma_rad, sigma_sigma_rad;   // the bins used
};
// Throws std::invalid_argument with fewer than 2 usable bins (n >= 10, finite sigma > 0) or all at
// one speed.
OtsNoiseGrowth fit_ots_noise_growth(std::span<const calib::OtsNoiseEstimate::Bin> bins, StillNoise rest = {});

// The motion calibration's per-axis RMS residual of the gyro map at each trial offset
// (estimate_gyro_map refitted there): the cost whose minimum is the time offset.
std::vector<std::pair<double, double>> time_offset_cost(const calib::GyroIntegral& gyro,
                                                        std::span<const calib::OrientationIncrement> increments,
                                                        std::span<const double> offsets_s,
                                                        const calib::MotionCalibrationOptions& options = {});

// A stream's rate from its stamps t_i (increasing): each stamp's frame index k_i from the median
// spacing (so missing frames leave gaps in k), then t_i = t0 + k_i T by least squares; rate = 1/T.
struct RateEstimate {
  double rate_hz = 0.0, sigma_hz = 0.0;
  double jitter_s = 0.0;  // RMS of the stamps about the line
  std::size_t samples = 0;
};
// Throws std::invalid_argument with fewer than 3 stamps or a zero median spacing.
RateEstimate stream_rate(std::span<const TimeNs> t_ns);

// The frames missing from a stream of nominal rate `rate_hz` inside the spans [a, b]: expected
// = sum (b - a) rate, seen = the stamps inside; p = 1 - seen / expected (at least 0). Missing
// frames come in runs (gaps over 1.5 periods); the binomial sigma sqrt(p (1 - p) / expected) is
// scaled by the square root of the mean run length, as runs, not frames, are the independent events.
struct DropoutEstimate {
  double probability = 0.0, sigma = 0.0;
  double expected_frames = 0.0;
  std::size_t seen_frames = 0, runs = 0;
  double mean_run_frames = 0.0;
};
DropoutEstimate estimate_dropouts(std::span<const TimeNs> t_ns, std::span<const std::pair<TimeNs, TimeNs>> spans,
                                  double rate_hz);

// The gyro's white noise density per axis from its own samples, without the OTS: the second
// differences d_k = w_(k+1) - 2 w_k + w_(k-1) of a white sequence of per-sample sigma have the
// variance 6 sigma^2, and density = sigma sqrt(dt). Taken from the mean |d_k| (E|x| = sigma
// sqrt(2 / pi) for a normal x: steadier on a quantised gyro than the median) over the triplets
// inside `spans` (all of them when empty) whose two spacings are equal within 10 % (gaps left out).
// A smooth motion adds little at the sampling rate (a rate changing by a in a period adds a
// second difference of about a'' dt^2), so in motion the figure bounds the sensor's white noise
// from above; an error the disagreement of gyro and OTS shows at seconds but this does not is
// not the gyro's white noise. A gyro that low-passes its output gives less than its white
// density (compare the rest's figure with its Allan deviation's). Zero with fewer than 100 triplets.
struct HighFrequencyNoise {
  Vec3 density = Vec3::Zero();  // [rad/s/sqrt(Hz)]
  std::size_t triplets = 0;
};
HighFrequencyNoise gyro_high_frequency_noise(std::span<const TimeNs> t_ns, std::span<const Vec3> rate,
                                             std::span<const std::pair<TimeNs, TimeNs>> spans = {});

// A gyro bias that follows the specific force f (a MEMS gyro's g-sensitivity, b = c + K f), from the
// motion cut into chunks of chunk_s. Each chunk's bias, with the gyro map G fixed (y = G (g - b dt)
// for an increment's OTS rotation y and gyro integral g over dt on the IMU clock, offset_s applied):
//   b_j = sum dt (g - G^-1 y) / sum dt^2  over its increments,
// against the chunk's mean specific force f_j (IMU2 axes, the accelerometer's samples inside it):
// b_j = c + K f_j + e_j by least squares per gyro axis; the scatter of e_j gives the sigmas (n - 4
// degrees of freedom). `significant`: an entry of K beyond 3.5 of its sigmas (for independent chunk
// errors about 1 % over the nine with the 40 chunks required at least: Student's t on 36 degrees of
// freedom; with fewer chunks the t tails make it several per cent). Throws std::invalid_argument
// with fewer than kMinGSensitivityChunks chunks or a specific force that does not vary enough to
// separate K from c.
inline constexpr std::size_t kMinGSensitivityChunks = 40;
struct GSensitivityFit {
  Mat3 K = Mat3::Zero(), K_sigma = Mat3::Zero();  // [rad/s per m/s^2]; row: gyro axis, column: force axis
  Vec3 residual_sigma_rad_s = Vec3::Zero();       // of a chunk's bias about the fit, per axis
  Vec3 force_spread_m_s2 = Vec3::Zero();          // sd of the chunks' mean specific force, per axis
  std::size_t chunks = 0;
  double chunk_s = 0.0;
  bool significant = false;
};
GSensitivityFit fit_g_sensitivity(const calib::GyroIntegral& gyro, std::span<const calib::OrientationIncrement> increments,
                                  std::span<const TimeNs> accel_t_ns, std::span<const Vec3> accel, double offset_s,
                                  const Mat3& G, double chunk_s = 2.5);

}  // namespace otsimu::characterisation
