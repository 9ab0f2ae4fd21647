#pragma once
// One filter over one sample stream, scored against a reference orientation: the divergence
// metrics of section 6 of the design brief, computed in this one place for `otsimu bench`
// (the simulated truth), `otsimu replay` (a recording's truth, or the OTS frames it withholds)
// and `otsimu render` (the estimate at every IMU2 sample, for the frames of a clip).
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <vector>

#include "fusion/filter.hpp"
#include "sim/sensors/stream.hpp"

namespace otsimu::bench {

struct FilterRunMetrics {
  double divergence_rate_deg_s = 0.0;  // LS slope of e(t) over the occlusion window
  double end_rate_deg_s = 0.0;         // e(end of window) / window length
  double end_error_deg = 0.0;
  double tip_error_mm = 0.0;           // at the end of the window, instrument length L
  double rms_visible_deg = 0.0;        // fused, over the last visible seconds before occlusion
  // NaN where there is nothing to compare with (no reference at the window's start or end, no
  // true bias): the summaries skip NaN, where a 0 would pass for perfect consistency.
  double predicted_rate_deg_s = std::numeric_limits<double>::quiet_NaN();  // sqrt(trace P_bias) in O at occlusion start
  double nees_theta_start = std::numeric_limits<double>::quiet_NaN();      // at occlusion start (3 dof)
  double nees_theta_end = std::numeric_limits<double>::quiet_NaN();        // at occlusion end (3 dof)
  double nees_bias_start = std::numeric_limits<double>::quiet_NaN();       // gyro bias at occlusion start (3 dof)
  double nis_mean = 0.0;               // over the run's OTS updates
  int nis_dof = 0;
  std::int64_t nis_count = 0;
  std::int64_t ots_used_in_window = 0;  // OTS updates accepted inside the window (must be 0)
  FilterDiagnostics diagnostics;
};

// One filter's time series on a coarse grid, for the plots.
struct FilterTrace {
  std::vector<double> t_s;     // seconds from the tracking start
  std::vector<float> error_deg;
  std::vector<float> sigma_deg;   // sqrt(trace P_theta)
  std::vector<float> nees_theta;  // 3-dof orientation NEES
  std::vector<float> nis;         // mean NIS of the OTS updates since the previous point; NaN if none
  std::vector<int> nis_count;     // how many updates that mean is of
  int nis_dof = 0;
};

struct EvaluationWindow {
  TimeNs tracking_start_ns = 0;   // samples stamped at or before this are not given to the filter
  TimeNs occlusion_start_ns = 0;
  TimeNs occlusion_end_ns = 0;
  // The visible-phase RMS is taken over the last `visible_rms_s` before the occlusion, and not
  // before visible_from_ns (e.g. the end of an earlier window of the same recording).
  double visible_rms_s = 5.0;
  TimeNs visible_from_ns = 0;
};

// Sets q_OM to the reference orientation at t_ns and returns true, or returns false when the
// reference has nothing there (a recording's gaps). Called at every IMU2 sample time.
using ReferenceFn = std::function<bool(TimeNs t_ns, Quat& q_OM)>;

// Called after every IMU2 prediction once the filter is initialised; `reference` is null where
// the reference has nothing.
using EstimateObserver = std::function<void(TimeNs t_ns, const FilterEstimate& estimate, const Quat* reference)>;

struct EvaluationInputs {
  const sensors::SampleStream* stream = nullptr;
  const std::vector<sensors::StreamEvent>* events = nullptr;  // arrival order of *stream
  EvaluationWindow window;
  ReferenceFn reference;
  // The tip error is taken at instrument_length_m along tip_dir_M (marker frame; e.g. the
  // pivot-calibrated tip offset), the metric's instrument length (section 6 of the brief).
  Vec3 tip_dir_M = Vec3::UnitZ();
  double instrument_length_m = 0.3;
  Quat q_MI2 = Quat::Identity();        // what the filter was told (bias covariance into O)
  // The true IMU2 gyro bias at the occlusion start, for the bias NEES (simulations only).
  std::optional<Vec3> true_gyro_bias_at_occlusion;
  double trace_step_s = 0.1;            // grid of FilterTrace (10 Hz)
};

// Feeds the stream to the filter in arrival order and scores it. `trace` and `observer` may be
// empty. The filter is used as given (freshly made for a run).
FilterRunMetrics evaluate_filter(Filter& filter, const EvaluationInputs& in, FilterTrace* trace = nullptr,
                                 const EstimateObserver& observer = {});

// x^T P^-1 x for a 3-vector; NaN when P is not positive definite.
double nees3(const Vec3& error, const Mat3& cov);

}  // namespace otsimu::bench
