# A small synthetic tuning problem: the sensors err exactly as the filters' noise model says
# (white gyro noise and a bias random walk, the OTS noise on the pose, a bias step since the
# start-up rest, no scale or misalignment errors, the calibration known), so the covariances
# derived by formula (fusion/filters/noise.hpp, every tuning scale 1) are the right ones, and a
# tuner started far from them has a known answer to come back to. Short runs for tests and the
# README's example of `otsimu tune`.
name: synthetic
description: >
  10 deg / 4 s sine after a 2 s rest; 8 s visible, then 5 s occluded while moving. Only the
  noise the filters model: white gyro noise, gyro bias random walk, a 0.03 deg/s bias step at the
  start of the motion, OTS pose noise of 0.12 deg per axis.
seed: 11
runs: 16
calibration:
  source: truth
motion:
  rest_s: 2
  type: sine
  amplitude_deg: 10
  period_s: 4
ots:
  model: pose
  orientation_noise_deg: 0.12
  position_noise_mm: 0.25
occlusion:
  accumulate_s: 8
  window_s: 5
imu:
  gyro:
    turn_on_bias_sigma_deg_s: 0.05
    bias_instability_deg_s: 0
    scale_factor_sigma: 0
    misalignment_sigma_deg: 0
    quantisation_deg_s: 0
    range_deg_s: 0
    bias_step_deg_s: [0.03, -0.03, 0.03]
    bias_step_time_s: 2
filters: [eskf]
variants:
  - label: period 4 s
  - label: period 2 s
    motion: {period_s: 2}
  - label: accumulated 4 s
    occlusion: {accumulate_s: 4}
