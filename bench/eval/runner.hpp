#pragma once
// The benchmark runner: one Scenario variant -> ground truth once (physics is deterministic) ->
// Monte Carlo over runs, where only the sensor noise is drawn per run -> per-run metrics for every
// filter on the very same sample streams. Results are indexed by run, so they are identical for
// any thread count.
#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "bench/eval/evaluate.hpp"
#include "bench/scenario/scenario.hpp"
#include "fusion/calibration/accel_fit.hpp"
#include "fusion/calibration/alignment.hpp"
#include "fusion/filter.hpp"
#include "fusion/filters/config.hpp"
#include "sim/sensors/stream.hpp"
#include "sim/sensors/truth.hpp"
#include "sim/trajectory.hpp"
#include "sim/truth_recorder.hpp"

namespace otsimu::bench {

// What one run's calibration session read at each static pose that gave readings: the mean
// specific force of each IMU and the average OTS orientation (when seen in >= 3 frames). This is
// the costly part of Eq. (1)-(2) (simulating the session's sensors), and it is the same for every
// variant whose calibration settings, IMUs and seed agree (Tables 4 and 5 vary the occlusion).
struct CalibrationReadings {
  struct Pose {
    Vec3 a1, a2;
    std::optional<Quat> q_OM;
  };
  std::vector<Pose> poses;
  Vec3 true_accel_bias_I1 = Vec3::Zero();  // the run's turn-on draws (for the reports' errors)
  Vec3 true_accel_bias_I2 = Vec3::Zero();
};

// Readings per run index, shared by the variants that agree; safe to use from the worker threads.
class CalibrationReadingsCache {
 public:
  std::shared_ptr<const CalibrationReadings> get(std::uint64_t run, const std::function<CalibrationReadings()>& make);

 private:
  std::mutex mutex_;
  std::map<std::uint64_t, std::shared_ptr<const CalibrationReadings>> runs_;
};

// What is deterministic about a variant: the truth of the tracking run and of the calibration
// sequence, and the sensor parameters both use.
struct VariantSetup {
  sim::Model model;                    // the compiled testbed, shared by the variants of a run
  TruthTrajectory tracking;            // t = 0 is the start of the start-up rest
  sim::TruthRecordOptions tracking_options;  // the scene it was recorded in (OTS pose, hand)
  // The calibration sequence's static poses, one settled truth sample each. Empty when
  // calibration.source is truth (tracking runs). Shared between the variants of a file whose
  // calibration settings are equal: the sequence is the same physics.
  std::shared_ptr<const StaticTruth> calibration;
  std::string calibration_key;         // the settings the calibration truth was made from
  std::shared_ptr<CalibrationReadingsCache> calibration_readings;  // shared like `calibration`
  std::string calibration_readings_key;  // its settings: calibration_key's, the IMUs and the seed
  sim::CalibrationSequence calibration_sequence;
  sensors::SensorSuiteParams tracking_sensors;
  sensors::SensorInputs tracking_inputs;  // the IMUs' truth at their readings, shared by the runs
  sensors::SensorSuiteParams calibration_sensors;  // no scheduled occlusion, no drop-outs
  TimeNs tracking_start_ns = 0;        // end of the rest: filters start here
  TimeNs occlusion_start_ns = 0;
  TimeNs occlusion_end_ns = 0;
  Mat3 ots_cov_theta_O = Mat3::Zero();  // predicted OTS orientation noise at the tracking start
  double physics_s = 0.0;              // wall time spent in MuJoCo
};

// The OTS model's parameters for a scenario's `ots:` keys (units converted; no occlusion windows).
sensors::OtsParams ots_params(const OtsSpec& spec);

// The truth sample at t_ns on the truth's own grid (the sample at floor(t / dt), clamped): what
// every metric of a simulated run compares with.
const TruthSample& truth_on_grid(const TruthTrajectory& truth, TimeNs t_ns);

// Builds the MuJoCo testbed and records the truth. Throws MujocoError / std::invalid_argument.
// With `previous` (the setup of an earlier variant) its compiled model is reused, and its
// calibration truth when the calibration settings agree.
// PrepareOptions: whether to simulate the calibration sequence, and on how many threads.
// A recorded motion (motion.type recorded) instead records the hand-held rig (models/handheld.xml)
// along the scenario's fitted recording (sim/recorded_truth.hpp): truth t = 0 is the recording's
// instant motion.recorded_origin_ns, the step the largest divisor (<= 1 ms) of both IMU periods,
// no calibration sequence (the loader asks for calibration.source: truth).
struct PrepareOptions {
  // false skips the calibration sequence (`otsimu simulate` with the truth calibration, replay).
  bool with_calibration = true;
  // 2 or more: the calibration sequence's physics runs on a second thread, on its own World of
  // the same compiled model, beside the tracking truth (they share no state: the results are
  // those of one thread).
  int threads = 1;
  // Also simulate this run's calibration session there (into the setup's readings cache): what
  // `otsimu simulate` of one run estimates its calibration from.
  std::optional<std::uint64_t> calibration_run;
  // When set, the tracking truth is published here as it is recorded, for a reader on another
  // thread (TruthProgress: the returned setup's tracking.samples are that storage, and a failure
  // abandons it before it is freed). Not for a recorded motion.
  TruthProgress* truth_progress = nullptr;
};
VariantSetup prepare_variant(const Scenario& scenario, const VariantSetup* previous = nullptr,
                             const PrepareOptions& options = {});

// One run's calibration, estimated from simulated static poses (or taken from the truth).
struct CalibrationOutcome {
  FusionCalibration fusion;           // what the filters are given
  bool estimated = false;
  calib::SphereFit sphere_I1, sphere_I2;
  std::optional<calib::EllipsoidFit> ellipsoid_I1, ellipsoid_I2;
  std::optional<calib::AlignmentResult> alignment;
  Vec3 accel_bias_error_I1 = Vec3::Zero();  // estimate - truth [m/s^2]
  Vec3 accel_bias_error_I2 = Vec3::Zero();
  double q_MI2_error_deg = 0.0;
  double q_OI1_error_deg = 0.0;             // about the observable axes only when not fully known
  double gravity_dir_error_deg = 0.0;
  int poses_seen = 0;                       // poses with the marker visible (alignment)
  std::vector<Vec3> pose_means_I1, pose_means_I2;  // raw specific force per static pose [m/s^2]
};

// Simulates one run's calibration session over the static poses (`truth`, of `sequence`) with the
// sensors `sensors` and averages each pose.
CalibrationReadings read_calibration_session(const StaticTruth& truth, const sim::CalibrationSequence& sequence,
                                             const sensors::SensorSuiteParams& sensors, std::uint64_t seed,
                                             std::uint64_t run);

// Runs the calibration sequence's sensors for one run (or takes them from the setup's cache) and
// fits Eq. (1) and Eq. (2). Throws
// std::invalid_argument when the pose set is degenerate (the fit's own message).
CalibrationOutcome estimate_calibration(const Scenario& scenario, const VariantSetup& setup, std::uint64_t run);

// The density [unit/s/sqrt(Hz)] of a triad's bias drift as a filter's random walk sees it: the
// random walk's, plus a first-order Gauss-Markov instability of steady-state sigma and correlation
// time tau, which drives its state with white noise of PSD 2 sigma^2 / tau, so that over horizons
// << tau it is a random walk of that density (the largest axis's).
double bias_drift_density(double random_walk, const sensors::TriadErrors& triad);

// The filters' settings for a scenario: noise derived by formula from the sensor parameters
// (Kalibr densities, Gauss-Markov instability as its random-walk equivalent, the OTS model's
// predicted covariance), then the scenario's per-filter tuning.
FilterConfig derive_filter_config(const Scenario& scenario, const FilterSpec& spec, const VariantSetup& setup);

struct RunMetrics {
  std::uint64_t run = 0;
  std::vector<FilterRunMetrics> filters;  // in Scenario::filters order
  double rms_visible_raw_deg = 0.0;       // raw OTS orientation error while visible
  double ots_noise_about_stage_axis_deg = 0.0;
  double gyro_bias_truth_change_deg_s = 0.0;  // |true bias at occlusion - start-up estimate|
  CalibrationOutcome calibration;
};

// Error traces for the plots: every run on a coarse grid (10 Hz) over the whole tracking run.
struct RunTraces {
  std::vector<double> t_s;                     // shared grid, seconds from the tracking start
  std::vector<std::vector<float>> error_deg;   // [filter][k]
  std::vector<std::vector<float>> sigma_deg;   // [filter][k]: sqrt(trace P_theta)
  std::vector<std::vector<float>> nees_theta;  // [filter][k]: 3-dof orientation NEES
  std::vector<std::vector<float>> nis;         // [filter][k]: mean NIS since the previous point; NaN if none
  std::vector<std::vector<int>> nis_count;     // [filter][k]: the number of updates behind that mean
  std::vector<int> nis_dof;                    // [filter]

  // Appends the next filter's trace (the first one's grid becomes t_s).
  void add(FilterTrace&& trace);
};

struct MonteCarloResult {
  std::vector<RunMetrics> runs;  // by run index
  std::vector<RunTraces> traces;  // by run index
  double wall_s = 0.0;
  bool interrupted = false;
};

struct MonteCarloOptions {
  int runs = 0;      // 0: the scenario's
  int threads = 1;
  std::uint64_t first_run = 0;
  // Called after each finished run with (done, total); from worker threads, serialised.
  std::function<void(int, int)> progress;
  std::function<bool()> stop;  // polled between runs (e.g. Ctrl-C)
};

// Calls body(i) for i in [0, runs) on `threads` threads (the calling one included), each index
// once; progress(done, runs) after each, serialised; stops early when stop() turns true (returns
// false then). The first exception of a body is rethrown after all threads have joined.
bool parallel_runs(int runs, int threads, const std::function<void(int)>& body,
                   const std::function<void(int, int)>& progress = {}, const std::function<bool()>& stop = {});

// What `otsimu render` watches of one run: the sensor streams, and one filter's estimate at
// every IMU2 sample.
struct RunObserver {
  std::function<void(const sensors::SensorRun&)> on_streams;
  std::size_t filter_index = 0;  // into Scenario::filters
  EstimateObserver on_estimate;
};

// What every filter of one run shares: the sensor streams, the calibration estimated from that
// run's static poses (or the truth), the start-up-rest gyro bias, and the truth figures the
// metrics compare with. Deterministic in (scenario seed, run); reusable across filter tunings
// (otsimu tune evaluates every candidate on the same prepared runs).
struct PreparedRun {
  std::uint64_t run = 0;
  sensors::SensorRun sensors;
  std::vector<sensors::StreamEvent> events;  // arrival order of sensors.stream
  CalibrationOutcome calibration;
  FusionCalibration filter_calibration;      // calibration.fusion with the start-up-rest gyro bias
  Vec3 true_gyro_bias_at_occlusion = Vec3::Zero();  // IMU2, for the bias NEES
  double rms_visible_raw_deg = 0.0;
  double ots_noise_about_stage_axis_deg = 0.0;
  double gyro_bias_truth_change_deg_s = 0.0;
};
PreparedRun prepare_run(const Scenario& scenario, const VariantSetup& setup, std::uint64_t run);

// One filter on a prepared run, scored against the truth; `trace` and `observer` may be empty.
FilterRunMetrics run_filter(const Scenario& scenario, const VariantSetup& setup, const PreparedRun& prepared,
                            const FilterSpec& spec, FilterTrace* trace = nullptr,
                            const EstimateObserver& observer = {});

// One run of every filter on the same streams (prepare_run, then run_filter for each);
// `traces` and `observer` may be null.
RunMetrics run_once(const Scenario& scenario, const VariantSetup& setup, std::uint64_t run, RunTraces* traces,
                    const RunObserver* observer = nullptr);

MonteCarloResult run_monte_carlo(const Scenario& scenario, const VariantSetup& setup, const MonteCarloOptions& options);

// The 1-sigma 3-axis bias estimation floor for this scenario's OTS noise (predicted covariance,
// per principal axis) and gyro noise after `visible_s` of visibility [deg/s]:
// sqrt(sum_i floor_i^2) of metrics::bias_estimation_floor, the RMS of |bias error|.
double bias_floor_deg_s(const Scenario& scenario, const VariantSetup& setup, double visible_s);

}  // namespace otsimu::bench
