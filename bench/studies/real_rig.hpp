#pragma once
// What `otsimu replay` does to a real rig's recording before and after the filters run, apart
// from reading it (replay.hpp) and scoring it (evaluate.hpp):
//
//   door     sanity of the data against its declared units: |accel| and the gyro at rest, the
//            time stamps' rate (check_rest_units, check_time_rate)
//   rest     the start-up rest found from the data (detect_startup_rest)
//   thin     the optical stream thinned to a tracker's rate; the full-rate stream, less the frames
//            kept, becomes the reference (thin_ots)
//   windows  N occlusion windows of L s placed during movement after V s visible (place_windows)
//   motion   temporal and spatial calibration and the OTS noise from the visible motion
//            (fusion/calibration/motion_calibration.hpp), applied to the stream the filters see
//   faults   synthetic sensor errors added to the real data (inject_faults)
//   health   a warning block per filter after the run (health_warnings)
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "bench/report/report.hpp"
#include "fusion/calibration/motion_calibration.hpp"
#include "sim/sensors/stream.hpp"

namespace otsimu::bench {

using Span = std::pair<TimeNs, TimeNs>;  // [first, second] in ns

// --- door ---------------------------------------------------------------------------------------
// Throws std::invalid_argument naming the likely cause when the IMU2 samples in [from, to]
// (the start-up rest) have |accel| more than 20 % away from g0 in m/s^2 (naming the unit the
// mean would fit: g0, mg, mm/s^2, ...) or a mean gyro rate above 0.2 rad/s (deg/s read as rad/s).
void check_rest_units(const sensors::SampleStream& stream, TimeNs from_ns, TimeNs to_ns, const std::string& source);
// Throws std::invalid_argument when the median rate of the stamps is outside 1 Hz - 10 kHz,
// naming the time unit that would put it inside (source: the file, `what`: "IMU" / "OTS").
void check_time_rate(TimeNs median_spacing_ns, const std::string& source, const std::string& declared_unit);
// Throws std::invalid_argument when the OTS turns `ratio` times as far as the gyro says (over the
// visible motion) for a ratio outside [0.5, 2], naming the likely unit (57.3: rad/s read as deg/s).
void check_gyro_scale(double ratio, const std::string& source);

// --- rest ---------------------------------------------------------------------------------------
struct RestDetection {
  TimeNs end_ns = 0;             // the rest is [first IMU2 sample, end_ns]
  double gyro_noise_rad_s = 0;   // per-axis std over the first block (one sample)
  double accel_noise_m_s2 = 0;
};
// The still period at the start: blocks of block_s whose IMU2 gyro and accelerometer standard
// deviations stay below k times those of the quietest of the first blocks (and absolute caps);
// the rest ends one block before the first that does not. Throws std::invalid_argument when
// it is shorter than min_s (no still start: give --rest).
RestDetection detect_startup_rest(const sensors::SampleStream& stream, double block_s = 0.25, double k = 4.0,
                                  double min_s = 1.0);

// --- thin ---------------------------------------------------------------------------------------
struct ThinnedOts {
  std::vector<OtsSample> kept;      // one visible frame per 1/rate_hz (the first at or after each tick)
  std::vector<OtsSample> reference;  // the other visible frames
};
ThinnedOts thin_ots(const std::vector<OtsSample>& frames, double rate_hz);

// --- windows ------------------------------------------------------------------------------------
// Movement spans from the IMU2 gyro: |omega - bias| above threshold_rad_s, smoothed over
// smooth_s, spans shorter than min_s dropped.
std::vector<Span> movement_from_gyro(const sensors::SampleStream& stream, const Vec3& bias, double threshold_rad_s = 0.1,
                                     double smooth_s = 0.5, double min_s = 1.0);
struct WindowPlacement {
  int count = 5;
  double length_s = 5.0;
  double min_visible_s = 10.0;  // visible time before each window (since the tracking start or the previous window)
};
// N windows of L s inside movement spans, each after at least V s since the tracking start or the
// previous window's end, spread evenly over the movement time. Times in ns. Throws
// std::invalid_argument saying how many fit when fewer than N do.
std::vector<Span> place_windows(const std::vector<Span>& movement, TimeNs tracking_start_ns, TimeNs end_ns,
                                const WindowPlacement& p);

// --- motion calibration -------------------------------------------------------------------------
struct MotionCalibrationSettings {
  bool time_offset = true;      // estimate and apply the IMU-OTS offset
  std::optional<double> given_offset_s;  // use this instead (--time-offset)
  bool gyro_map = true;         // estimate and apply R_MI2 and the gyro's scale / non-orthogonality
  bool ots_noise = true;        // the filters' OTS noise from the motion residuals
  double ots_noise_floor_rad = 0.01 * kRadPerDeg;  // never below this
  double max_offset_sigma_s = 2e-3;  // an offset less certain than this is not applied
  double gyro_noise_density = 0.0;   // the filters' figure [rad/s/sqrt(Hz)], subtracted from the residual
  calib::MotionCalibrationOptions fit;
};
struct MotionCalibrationResult {
  std::size_t increments = 0;
  std::optional<calib::TimeOffsetEstimate> offset;
  double offset_applied_s = 0.0;
  std::string offset_note;           // why it was (not) applied
  std::optional<calib::GyroMapEstimate> map;
  bool map_applied = false;
  std::string map_note;
  double r_mi2_change_deg = 0.0;     // angle between the given R_MI2 and the estimated one
  std::optional<calib::OtsNoiseEstimate> ots_noise;
  double ots_sigma_rad = 0.0;        // what the filters are given (floored)
  double ots_sigma_per_rad_s = 0.0;  // the speed term given (0 unless significant)
  std::string ots_noise_note;
  // The gyro's error in motion from the same residuals (noise.hpp: sigma_g and kappa); the filters
  // get the larger of this density and their own.
  double gyro_density = 0.0, gyro_per_rad_s = 0.0;
};
// Estimates on the frames the filters see (visible, windows withheld) after tracking_start_ns and
// applies them to `stream` (IMU stamps shifted by -offset; IMU2 rates multiplied by U) and to
// `q_MI2` (replaced by the estimated mounting). The caller re-measures the gyro bias at rest
// afterwards. Throws what check_gyro_scale throws.
MotionCalibrationResult calibrate_from_motion(sensors::SampleStream& stream, Quat& q_MI2, TimeNs tracking_start_ns,
                                              const MotionCalibrationSettings& settings, const std::string& source);
Json motion_calibration_json(const MotionCalibrationResult& r);
// A few lines for stdout.
std::string motion_calibration_text(const MotionCalibrationResult& r);

// --- faults -------------------------------------------------------------------------------------
struct FaultInjection {
  std::optional<Vec3> bias_step_rad_s;    // added to IMU2's gyro from at_ns on
  std::optional<Vec3> bias_ramp_rad_s2;   // added as ramp * (t - at_ns) from at_ns on
  TimeNs at_ns = 0;
  double dropout_probability = 0.0;       // each visible OTS frame after at_ns hidden with this probability
  std::uint64_t seed = 1;
  bool any() const { return bias_step_rad_s || bias_ramp_rad_s2 || dropout_probability > 0; }
};
// Both kinds; returns how many OTS frames were hidden. Replay hides the frames before the
// calibration from motion (which then sees only what the faulty tracker delivers) and adds the
// gyro faults after it (the rig's calibration is a property of the rig, measured before the fault).
std::size_t inject_faults(sensors::SampleStream& stream, const FaultInjection& f);
std::size_t inject_dropouts(sensors::SampleStream& stream, const FaultInjection& f);
void inject_gyro_faults(sensors::SampleStream& stream, const FaultInjection& f);
Json fault_json(const FaultInjection& f, TimeNs t0_ns, std::size_t frames_hidden);

// --- health -------------------------------------------------------------------------------------
// Per filter, the lines of its warning block (empty when healthy): gated > 5 % of the visible
// frames it was given, any re-initialisation or numerical repair, mean NEES at the windows' ends
// more than 3x outside its 95 % band, visible-phase RMS worse than the gyro-only filter's or the
// raw OTS's.
std::vector<std::pair<std::string, std::vector<std::string>>> health_warnings(const TrackingVariantResult& v);
std::string health_text(const TrackingVariantResult& v);

}  // namespace otsimu::bench
