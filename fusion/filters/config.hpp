#pragma once
// Settings of the three filters (paper, eskf, gyro): plain data, immutable once a filter is built.
// Units are in the names or the comments; every default is documented where it is declared.
#include "fusion/filters/noise.hpp"
#include "fusion/types.hpp"

namespace otsimu {

// The accelerometer tilt correction of the eskf (Eq. 2): gravity seen by IMU1 and by IMU2 must
// agree through R_OM, R_OI1 (a_I1 - b1) = R_OM R_MI2 (a_I2 - b2). It observes R_OM's tilt, not
// its rotation about gravity. It needs only gravity's direction in O from R_OI1, so it also works
// when FusionCalibration::q_OI1_known is false.
struct TiltOptions {
  bool enabled = true;
  bool only_when_occluded = true;   // while the OTS sees the marker it is by far the better sensor
  // The calibration residual of Eq. (2) is not white (the paper's Table 3: means of 0.002-0.003 g0,
  // RMS 0.007-0.011 g0): spacing the updates keeps its correlation from passing as information.
  double min_interval_s = 0.5;
  double misalignment_sigma_rad = 0.2 * kRadPerDeg;  // per-update floor added to the accel noise
  double max_norm_deviation_g0 = 0.05;   // skip when | |a| - g0 | / g0 exceeds this (either IMU)
  double max_rate_rad_s = 1.0;           // skip when |omega_I2| exceeds this
  // Below the skip limits the variance is inflated by (1 + (|omega| / rate_scale)^2) *
  // (1 + (norm deviation / norm_scale)^2): lever-arm and linear accelerations grow with motion.
  double rate_scale_rad_s = 0.2;
  double norm_scale_g0 = 0.01;
};

struct EskfOptions {
  bool estimate_gyro_scale = false;         // adds three gyro scale-factor error states
  double initial_gyro_scale_sigma = 0.01;   // [-] (1 %), when estimate_gyro_scale
  // Adds three IMU2 mounting-error states m (rates turn by R_MI2 Exp(m)); implies the scale states.
  bool estimate_gyro_misalignment = false;
  double initial_gyro_misalignment_sigma_rad = 0.5 * kRadPerDeg;
  double gate_probability = 0.9999;         // chi-square gate of OTS updates; 1 disables the gate
  // Robust OTS updates (real trackers have outlier frames): an innovation whose NIS lies beyond the
  // chi2(3) point of this probability (and inside the gate) is de-weighted to that NIS (Huber-like
  // covariance inflation). 0: off, every accepted frame at full weight (the paper's rig).
  double robust_probability = 0.0;
  // Adaptive OTS noise by covariance matching on the innovations: R = mean(r r^T - H P H^T) over
  // about the last adaptive_window accepted frames (isotropic, >= adaptive_floor x the configured
  // R). Off: R as configured (derived from the sensor model, or from the motion residuals).
  bool adaptive_ots_noise = false;
  int adaptive_window = 100;
  double adaptive_floor = 0.25;
  // After this many consecutive gated OTS frames the filter trusts the OTS again: orientation
  // re-initialised from it and the bias covariance re-opened (counted as a numerical repair).
  int max_consecutive_gated = 20;
  // IMU2 samples (with the filter state after each) kept to re-propagate from an OTS frame's
  // exposure time: it must cover the OTS latency (64 samples = 0.64 s at 100 Hz).
  int history_capacity = 64;
  // OTS frames whose exposure time is ahead of the newest IMU sample wait here for the IMU.
  int pending_capacity = 4;
  TiltOptions tilt;
};

// The paper's filter (section 2.2): Euler-angle KF, Eq. (3)-(5), gyro bias from the data
// accumulated while the marker is visible (section 2.2.2).
struct PaperOptions {
  // Until this much visible time has accumulated the start-up-rest bias is used.
  double bias_min_window_s = 2.0;
  // A visible stretch longer than this is closed and a new one opened, carrying the old one's
  // bias information as a prior (keeps the small-angle model of the least squares valid).
  double bias_max_window_s = 60.0;
  // Beyond this |pitch| the Euler angles are near their singularity (pitch = +-90 deg): the
  // prediction integrates on SO(3) instead and the OTS frame replaces the state.
  double pitch_limit_deg = 85.0;
};

struct FilterConfig {
  NoiseParams noise;
  // 1-sigma uncertainty of FusionCalibration::gyro_bias_I2 per axis [rad/s]. Not only the
  // start-up estimate's noise: the bias drifts after the rest (temperature, shock; the paper's
  // motivation), so the default leaves room to learn it.
  double initial_gyro_bias_sigma_rad_s = 0.1 * kRadPerDeg;
  EskfOptions eskf;
  PaperOptions paper;

  // Throws std::invalid_argument naming the field and its value.
  void validate() const;
};

}  // namespace otsimu
