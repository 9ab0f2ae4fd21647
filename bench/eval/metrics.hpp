#pragma once
// The metrics of docs/DESIGN.md section 6, defined once and used by bench, replay, tune and render.
#include <span>
#include <vector>

#include "fusion/types.hpp"

namespace otsimu::metrics {

// Orientation error e = |Log(R_true^T R_est)| [rad].
double orientation_error_rad(const Quat& q_true, const Quat& q_est);

// Tip error of an instrument of length L whose marker position is known: the distance between
// R_true * l and R_est * l with l = L * tip_dir_M [m]. The paper's figure (0.0193 deg/s for 5 s at
// 300 mm -> 0.5 mm) is this quantity for a tip perpendicular to the error axis.
double tip_error_m(const Quat& q_true, const Quat& q_est, const Vec3& tip_dir_M, double length_m);

// Slope of the least-squares line e(t) = a + b t [unit of e per second]. Needs >= 2 points with
// distinct times; otherwise NaN.
double least_squares_slope(std::span<const double> t_s, std::span<const double> e);

// Summary statistics over Monte Carlo runs. Percentiles by linear interpolation between order
// statistics (type 7, as numpy's default), so small-sample figures are reproducible elsewhere.
struct Stats {
  double mean = 0, rms = 0, median = 0, p95 = 0, min = 0, max = 0, stddev = 0;
  std::size_t count = 0;
};
Stats summarise(std::vector<double> values);
double percentile(std::vector<double> values, double p);  // p in [0, 100]

// Two-sided chi-square band for the mean of `count` independent chi2(dof) variables, i.e.
// chi2(count * dof) / count, at the given probability (e.g. 0.95). Exact (incomplete gamma).
struct Band {
  double lower = 0, upper = 0;
};
Band chi_square_mean_band(int dof, std::size_t count, double probability = 0.95);
// Quantile of chi2(dof) (for gates and bands), to ~1e-12 relative.
double chi_square_quantile(int dof, double probability);

// The best achievable 1-sigma gyro-bias knowledge for one axis after `duration_s` of visibility:
// angle + bias state, gyro white noise density `gyro_noise_density` [rad/s/sqrt(Hz)] driving the
// angle, OTS angle measurements of sigma `ots_sigma_rad` every `ots_period_s`, no prior on either.
// Computed by the information-form (optimal linear) recursion, exact for this linear model.
double bias_estimation_floor(double ots_sigma_rad, double ots_period_s, double gyro_noise_density,
                             double duration_s, double gyro_random_walk = 0.0);

}  // namespace otsimu::metrics
