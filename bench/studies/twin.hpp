#pragma once
// The digital twin of a real recording (`otsimu twin`): the simulator, driven along the
// recording's own motion (motion.type: recorded) with the sensor models fitted to it (`otsimu
// characterise`), is drawn N times; each draw is replayed exactly as the real recording is (the
// same start-up rest, occlusion windows, OTS thinning, motion calibration and filters, through
// bench::replay), and the real figures are set against the twin's distribution of the same
// figures. A twin predicts the rig when the real figure lies inside the twin's 5-95 % band.
//
// The figure compared is a filter's end-of-window orientation error, averaged over the windows
// of one replay (the real recording gives one such mean, each twin draw another), and the ratio
// of two filters' means (e.g. eskf / gyro), the real one against the twin's median.
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "bench/eval/runner.hpp"
#include "bench/scenario/scenario.hpp"
#include "bench/studies/replay.hpp"

namespace otsimu::bench {

struct TwinOptions {
  int runs = 0;     // 0: the scenario's runs
  int threads = 1;
  std::function<void(int, int)> progress;  // (done, total), serialised
  std::function<bool()> stop;              // polled between draws
};

inline constexpr double kTwinBandLow = 0.05;
inline constexpr double kTwinBandHigh = 0.95;

struct TwinFilterComparison {
  std::string filter;
  double real_deg = std::numeric_limits<double>::quiet_NaN();  // mean end error over the real windows
  std::vector<double> twin_deg;  // per draw, the same mean (NaN when a draw had no reference)
  double twin_low_deg = std::numeric_limits<double>::quiet_NaN();     // 5 % quantile
  double twin_median_deg = std::numeric_limits<double>::quiet_NaN();
  double twin_high_deg = std::numeric_limits<double>::quiet_NaN();    // 95 % quantile
  bool real_in_band() const { return real_deg >= twin_low_deg && real_deg <= twin_high_deg; }
};

// numerator / denominator of two filters' mean end errors.
struct TwinRatio {
  std::string numerator, denominator;
  double real = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> twin;  // per draw
  double twin_median = std::numeric_limits<double>::quiet_NaN();
  // twin_median / real - 1.
  double relative_error() const { return twin_median / real - 1.0; }
};

struct TwinVariantResult {
  std::string label;
  std::vector<TwinFilterComparison> filters;  // in the replay's filter order
  std::vector<TwinRatio> ratios;              // every fusion filter against `gyro`, when both ran
  int draws = 0;
  double physics_s = 0.0;
  double wall_s = 0.0;
  bool interrupted = false;
};

// The mean over windows (runs of the replay's one variant) of each filter's end error [deg],
// NaN windows skipped; NaN when every window is NaN.
std::vector<double> mean_end_errors(const ReplayResult& replay);

// Draws the twin of `variant` (a scenario with recorded motion) `options.runs` times and replays
// each draw with `settings` (those the real recording was replayed with: its rest and windows),
// then compares with `real`, the real recording's replay with the same settings. The draws use
// the scenario's seed and run indices 0..runs-1, as `otsimu bench` would.
// `real_recording` tells the twin which streams the rig has (no IMU1: the twin's is dropped) and
// its time origin. The scenario's calibration.mounting_error_deg is applied, as in the bench, to
// the R_MI2 the filters are told (settings.calibration).
TwinVariantResult run_twin(const Scenario& variant, const Recording& real_recording, const ReplaySettings& settings,
                           const ReplayResult& real, const TwinOptions& options);

}  // namespace otsimu::bench
