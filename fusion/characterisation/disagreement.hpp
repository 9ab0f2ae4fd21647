#pragma once
// The gyro and the OTS in motion, from how their disagreement grows with the interval (`otsimu
// characterise`, the twin scenarios). At rest the Allan deviation (allan.hpp) gives the gyro's
// white noise and the frame-to-frame spread the OTS's; a real rig in motion shows more of both,
// and on other time scales: an OTS pose error that is not white (the error of a marker fit is a
// smooth function of where the marker is in the camera's volume, so a moving marker carries it
// along for a while) and a gyro bias that wanders on the scale of the occlusion windows, which a
// rest of 20 s cannot resolve.
//
// The structure function of the residual over an interval of length T,
//   r(t, T) = Log( dR_gyro(t, t+T)^T  R_OM(t)^T R_OM(t+T) )      (the gyro map G and bias b applied,
//                                                                 its stamps shifted by the offset),
// per axis, for white OTS noise s, a first-order Gauss-Markov OTS error (sigma_c, tau_c) at each
// end, a white gyro noise of density N and a Gauss-Markov gyro bias (sigma_b, tau_b):
//   D(T) = 2 s^2 + 2 sigma_c^2 (1 - exp(-T / tau_c)) + N^2 T
//          + 2 sigma_b^2 tau_b^2 (T / tau_b - 1 + exp(-T / tau_b)).
// The OTS's correlated term levels off at 2 sigma_c^2 after a few tau_c; the gyro's grow without
// bound (as T, then as T^2 up to tau_b, then as T again): the long intervals tell them apart.
// D is measured robustly (the median of |r|^2 over the intervals / 2.366: the median of a
// chi-square(3)) over intervals of 1, 2, 4, ... frames up to an eighth of the motion (an interval
// needs the frames at its two ends: a dropped frame removes the intervals that end on it). (2 s^2, 2 sigma_c^2, N^2, sigma_b^2) are fitted by non-negative weighted least squares
// at each (tau_c, tau_b) of a log grid, the taus by the grid's least cost; a Gauss-Markov term
// joins the two white ones only when it lowers that cost by more than the 95 % point of
// chi-square(2) (nested models, forward). The residual is in the
// marker frame at t+T: a marker that turns fast averages a body-frame bias down, as it does for
// the filters.
#include <cstddef>
#include <span>
#include <vector>

#include "fusion/calibration/motion_calibration.hpp"

namespace otsimu::characterisation {

struct DisagreementOptions {
  double max_lag_s = 30.0;         // the longest interval (also at most an eighth of the motion)
  std::size_t min_intervals = 20;  // intervals a lag needs to count
  // The grids of tau_c (at most a fifth of the longest interval: the term must level off inside
  // the data) and tau_b.
  double min_ots_tau_s = 0.02, max_ots_tau_s = 10.0;
  // A bias that decorrelates faster than a few seconds is white noise to a filter (and to this
  // fit: for T >> tau_b it grows as 2 sigma_b^2 tau_b T): the white term holds it.
  double min_bias_tau_s = 5.0, max_bias_tau_s = 1000.0;
  int tau_grid = 40;               // points of each grid
};

// A Gauss-Markov term: steady-state sigma, its 1 sigma, the correlation time and its 1-sigma range
// (where the profile cost stays within one scaled unit of its least).
struct GaussMarkovFit {
  double sigma = 0.0, sigma_sigma = 0.0;
  double tau_s = 0.0, tau_lo_s = 0.0, tau_hi_s = 0.0;
  bool resolved = false;  // in the model, sigma > 2 of its sigma, tau not at its grid's end (the gyro's: the upper)
};

struct DisagreementFit {
  // The measured structure function: interval [s], per-axis variance [rad^2], the independent
  // intervals behind it, and the model's value there.
  std::vector<double> lag_s, var_rad2, independent, model_rad2;
  double ots_white_rad = 0.0, ots_white_sigma_rad = 0.0;  // s
  GaussMarkovFit ots_correlated;                          // sigma_c [rad], tau_c
  double gyro_white_density = 0.0, gyro_white_density_sigma = 0.0;  // N [rad/s/sqrt(Hz)]
  GaussMarkovFit gyro_bias;                               // sigma_b [rad/s], tau_b
  double chi2_per_dof = 0.0;
};

// Throws std::invalid_argument with fewer than 6 usable lags (too short a motion).
DisagreementFit fit_disagreement(const calib::GyroIntegral& gyro, std::span<const calib::OrientationIncrement> increments,
                                 double offset_s, const Mat3& G, const Vec3& bias, const DisagreementOptions& options = {});

// D(T) of the model above, per axis [rad^2].
struct DisagreementModel {
  double ots_white_rad = 0.0, ots_correlated_rad = 0.0, ots_tau_s = 1.0;
  double gyro_white_density = 0.0, gyro_bias_rad_s = 0.0, gyro_bias_tau_s = 1.0;
  double operator()(double T_s) const;
};

}  // namespace otsimu::characterisation
