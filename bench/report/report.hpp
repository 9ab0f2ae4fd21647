#pragma once
// Reports of `otsimu bench` and `otsimu calibrate`: the summary JSON, runs.csv, the tables printed
// beside the paper's values, and the figures (PNG, PDF or SVG: plot::FigureFormat). Everything is computed from the per-run metrics
// of runner.hpp: no metric is defined here.
#include <filesystem>
#include <string>
#include <vector>

#include "bench/io/json.hpp"
#include "bench/report/plot.hpp"
#include "bench/eval/runner.hpp"
#include "bench/scenario/scenario.hpp"

namespace otsimu::bench {

// One finished variant of a tracking scenario.
struct TrackingVariantResult {
  Scenario scenario;
  double floor_deg_s = 0.0;  // bias_floor_deg_s after the accumulation time
  double physics_s = 0.0;
  Mat3 ots_cov_theta_O = Mat3::Zero();
  Vec3 stage_axis_O = Vec3::UnitZ();
  MonteCarloResult mc;
  // The occlusion windows to shade in the plots, in seconds from the tracking start, when they
  // are not the scenario's one window (a replay withholds several in one run).
  std::vector<std::pair<double, double>> occlusions_s;
};

// A finished Monte Carlo of one variant with what its reports need from the setup (the bias
// floor after the accumulation time, physics time, predicted OTS noise, stage axis).
TrackingVariantResult tracking_variant_result(const Scenario& s, const VariantSetup& setup, MonteCarloResult mc);

// summary.json's entry for a variant: label, swept values, per filter divergence_rate_deg_s
// {mean, rms, median, p95}, predicted_divergence_rate_deg_s, tip_error_mm {mean, p95},
// rms_visible_deg, nees, nis, and the paper's value.
Json tracking_variant_json(const TrackingVariantResult& v);
// One row per run and filter.
std::string tracking_runs_csv(const std::vector<TrackingVariantResult>& variants);
// The table on stdout for a scenario's variants.
std::string tracking_table(const std::vector<TrackingVariantResult>& variants);
// Figures: error through the window with the filter's 3σ band (per variant; when one filter's
// error dwarfs the others', a second panel zooms on theirs), and divergence against the swept key
// (accumulation time, period) when there are variants. Files named <figure><extension(format)>.
void plot_tracking(const std::vector<TrackingVariantResult>& variants, const std::filesystem::path& dir,
                   std::vector<std::filesystem::path>* written, plot::FigureFormat format);

// `otsimu bench --consistency`: per variant and filter, consistency_<scenario>_<i>_<filter>.png (or .pdf, .svg)
// with two panels over the run's trace grid: the orientation NEES averaged over the runs with
// the two-sided 95 % band of a mean of n chi-square(3) values (n = runs with a value there), and
// likewise the OTS NIS, whose points are each already a mean over the updates since the previous
// point (about rate x step of them, taken as round(ots.rate_hz x step) for the band).
void plot_consistency(const std::vector<TrackingVariantResult>& variants, const std::filesystem::path& dir,
                      std::vector<std::filesystem::path>* written, plot::FigureFormat format);

// Calibration experiment (Tables 2 and 3) over Monte Carlo runs.
struct CalibrationVariantResult {
  Scenario scenario;
  std::vector<CalibrationOutcome> runs;
  double wall_s = 0.0;
};
Json calibration_json(const CalibrationVariantResult& r);
std::string calibration_table(const CalibrationVariantResult& r);
// The Figure 4 analogue, written to `path` in `format`.
void plot_calibration(const CalibrationVariantResult& r, const std::filesystem::path& path, plot::FigureFormat format);

}  // namespace otsimu::bench
