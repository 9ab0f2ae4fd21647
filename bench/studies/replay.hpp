#pragma once
// `otsimu replay`, the library part: a user's recording (IMU and OTS files, optionally a truth)
// -> a sample stream -> the filters through occlusion windows injected by time -> the metrics of
// bench/eval/evaluate.hpp, packaged as a one-variant TrackingVariantResult so that bench/report/report.hpp
// writes the same summary.json entry, runs.csv and plots as `otsimu bench`. No printing.
//
// Occlusion by time windows: the OTS frames whose exposure stamp lies in [start, end) of any
// window are withheld from the filters (visible = false) and kept as the reference. Each window
// is one "run" of the variant: every filter runs over the whole recording with every window
// withheld (once per window, the same run each time; run k is scored over window k, its visible
// phase starting where window k-1 ended), so several windows give statistics like Monte Carlo
// runs do. Windows must be in time order without overlap. The bias floor of the report is that
// of the first window's accumulation time.
//
// The reference orientation (what e(t) is measured against):
//   - the truth file when given (slerp between its samples; exact at its sample instants, so a
//     1 kHz truth.csv gives the bench's truth_on_grid values at the IMU stamps), or else
//   - the recording's own visible OTS frames, withheld ones included: slerp between the two
//     frames around t, and no reference (a gap) when they are more than max_gap_periods median
//     frame periods apart. The OTS noise (~0.1 deg) then sits on e(t); the least-squares slope
//     stays unbiased, the visible-phase RMS reads as the OTS noise rather than the fusion error.
//
// Times on the command line are seconds from the recording's origin t0 = the earliest stamp in
// the IMU and OTS files (0 for `otsimu simulate` output, whose first OTS frame is at t = 0).
#include <cmath>
#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "bench/io/json.hpp"
#include "bench/studies/real_rig.hpp"
#include "bench/io/recording_io.hpp"
#include "bench/studies/replay_calibration.hpp"
#include "bench/report/report.hpp"
#include "bench/scenario/scenario.hpp"
#include "fusion/filter.hpp"
#include "sim/sensors/stream.hpp"

namespace otsimu::bench {

// How the OTS (and truth) file is laid out.
enum class PoseFileFormat {
  kOtsimu,  // ots.csv / truth.csv as `otsimu simulate` writes them (sim/sensors/stream.hpp)
  kCsv,     // generic CSV with a recording::ColumnMapping
  kPoses,   // 4x4 pose lines (recording::read_pose_lines), as ../shared/data/pivot-poses
};

struct RecordingFiles {
  // An HDF5 file holding both streams (bench/io/hdf5_recording.hpp, e.g. a BROAD trial); when set,
  // imu / ots below are not read.
  std::filesystem::path hdf5;
  std::string hdf5_layout = "broad";
  // IMU2 (on the marker). Without imu_columns: otsimu's imu.csv, both IMUs by its `sensor`
  // column. With: a generic CSV of IMU2 alone.
  std::filesystem::path imu;
  std::optional<recording::ColumnMapping> imu_columns;
  std::filesystem::path imu1;  // optional generic CSV of IMU1 (read with imu_columns)
  std::filesystem::path ots;
  PoseFileFormat ots_format = PoseFileFormat::kOtsimu;
  std::optional<recording::ColumnMapping> ots_columns;    // for kCsv
  std::filesystem::path truth;                            // optional; same format as the OTS
  std::optional<recording::ColumnMapping> truth_columns;  // for kCsv (default: ots_columns)
  recording::ReadOptions read;
};

// A time-ordered orientation series (a truth, or OTS frames) and interpolation in it.
struct OrientationSeries {
  std::vector<TimeNs> t_ns;
  std::vector<Quat> q_OM;
  // Largest spacing of the two samples bracketing t for which at() answers (0: no limit) [ns].
  TimeNs max_gap_ns = 0;
  // Slerp between the samples around t_ns; the sample itself at its own instant; false outside
  // the series or across a gap wider than max_gap_ns.
  bool at(TimeNs t_ns, Quat& q) const;
};

struct Recording {
  sensors::SampleStream stream;          // OTS visibility as recorded
  std::vector<Span> movement;            // from a `movement` column / dataset, when the file has one
  std::optional<OrientationSeries> truth;
  std::vector<recording::ReadReport> reports;  // one per file read through recording_io
  TimeNs t0_ns = 0;                      // origin of the command-line times
  std::string truth_source;              // file name, or empty
};

// Reads the files. Bad rows are skipped and counted (reports); a file whose bad rows dominate
// throws recording::RecordingError naming the first bad lines; otsimu's truth.csv is read
// strictly (sensors::CsvError at file:line:column). Throws std::invalid_argument when the IMU
// stream has no IMU2 sample or the OTS no visible frame.
Recording read_recording(const RecordingFiles& files);

// The calibration files (ReplayCalibration, load_replay_calibration, load_pivot_tip): bench/studies/replay_calibration.hpp.

struct ReplaySettings {
  std::vector<std::pair<double, double>> occlude_s;  // [start, end) from t0 [s], at least one
  double rest_s = 5.0;                  // filters start at t0 + rest_s
  FusionCalibration calibration;
  // The sensors and filters: `imu1`/`imu2` noise, OTS rate and latency, the filter specs
  // (tuning), as derive_filter_config reads them. A default Scenario is the project's IMU model.
  Scenario sensors;
  // The filters' OTS orientation noise in O [rad^2] (bench: the OTS model's prediction).
  Mat3 ots_cov_theta_O = Mat3::Identity() * std::pow(0.12 * kRadPerDeg, 2);
  double ots_sigma_per_rad_s = 0.0;  // the filters' OTS noise growth with the angular speed [rad per rad/s], when given
  Vec3 tip_dir_M = Vec3::UnitZ();
  double instrument_length_m = 0.3;
  double max_gap_periods = 1.5;         // OTS reference gaps (see above)
  // A real rig (real_rig.hpp). Thinning: the filters get one OTS frame per 1/ots_rate_hz, the
  // other frames (without --truth) become the reference, leaving out every frame the filters got.
  std::optional<double> ots_rate_hz;
  // Temporal / spatial calibration and the OTS noise from the visible motion; off: the recording
  // as it is (what a simulated recording needs to give the bench's figures exactly).
  bool motion_calibration = false;
  MotionCalibrationSettings motion;
  FaultInjection faults;                // added after the calibration, to what the filters see
};

struct ReplayResult {
  TrackingVariantResult variant;  // scenario = a description of the replay; one run per window
  std::size_t ots_withheld = 0;   // visible frames withheld by the windows
  std::size_t ots_visible_recorded = 0;
  std::vector<std::size_t> reference_points;  // per window: IMU2 instants with a reference
  std::string reference;          // "truth" or "withheld OTS frames"
  TimeNs tracking_start_ns = 0;
  std::vector<std::pair<double, double>> windows_s;  // as given
  FusionCalibration calibration;  // what the filters were given (gyro bias from the rest)
  std::optional<MotionCalibrationResult> motion;  // when settings.motion_calibration
  std::size_t ots_thinned_out = 0;  // full-rate frames not given to the filters (--ots-rate)
  std::size_t faults_hidden = 0;    // OTS frames hidden by the fault injection
  Mat3 ots_cov_theta_O = Mat3::Zero();  // the filters' OTS noise (from motion when estimated)
  double ots_sigma_per_rad_s = 0.0;
};

// Runs every filter of settings.sensors.filters over the recording. Throws std::invalid_argument
// when a window is empty, ends before the tracking start or outside the recording.
ReplayResult replay(const Recording& recording, const ReplaySettings& settings);

// The OTS orientation noise estimated from the visible frames in [from, to): the sample
// covariance of Log(R_i R_mean^T) (the marker must be still there). nullopt with fewer than 10.
std::optional<Mat3> ots_orientation_cov_at_rest(const sensors::SampleStream& stream, TimeNs from_ns, TimeNs to_ns);

// summary.json's replay-specific part: inputs and their bad-row counts, windows, reference,
// calibration. The per-filter metrics are tracking_variant_json(result.variant).
Json replay_inputs_json(const Recording& recording, const ReplayResult& result, const ReplayCalibration& calibration);

}  // namespace otsimu::bench
