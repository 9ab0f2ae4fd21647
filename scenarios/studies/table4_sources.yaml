# Which error source, at which magnitude, brings the `paper` filter to the published Table 4?
# Table 4's motion (10 deg / 5 s sine, stage stopped when the marker is lost) after 5, 10 and 20 s
# of accumulation (the grid), with each source switched on alone over an ideal rig, then today's
# defaults and the fitted magnitudes (docs/tables_revisited.md: the derivation, the fit and its
# commands). The seed is table4.yaml's, so "today's defaults" is the paper suite's Table 4 run.
#
# Why these sources: a gyro error proportional to the rate (scale s, misalignment A, and the R_MI2
# left by the calibration, delta) is, over one accumulation window, indistinguishable from a bias
# to the least squares of Eq. (5)'s bias: it absorbs |(S + A - [delta]x) u| times the LS slope of
# the stage angle, 12 A / (w T^2) = 3.8, 0.95, 0.24 deg/s after 5, 10, 20 s, and the stopped stage
# then diverges at that rate. Table 4 falls as 1 / T^2 down to the noise floor.
name: table4_sources
description: >
  Table 4's motion (10 deg / 5 s sine, 5, 10 or 20 s visible, 10 s occluded with the stage at rest)
  with the rate-proportional gyro errors, the calibration's residual and the OTS motion blur
  switched on one at a time, then together at today's and at the fitted magnitudes.
seed: 4
runs: 60
motion:
  rest_s: 5
  type: sine
  amplitude_deg: 10
  period_s: 5
  moving_during_occlusion: false
occlusion:
  accumulate_s: 10
  window_s: 10
calibration:
  source: truth
imu:
  gyro:
    bias_step_deg_s: [0.03, -0.03, 0.03]
    bias_step_time_s: 5
    scale_factor_sigma: 0
    misalignment_sigma_deg: 0
filters: [paper, eskf, gyro]
grid:
  occlusion.accumulate_s: [5, 10, 20]
variants:
  - label: none
  - label: gyro scale 1 %
    imu: {gyro: {scale_factor_sigma: 0.01}}
  - label: gyro misalignment 6 mrad
    imu: {gyro: {misalignment_sigma_deg: 0.344}}
  - label: calibration estimated
    calibration: {source: estimated}
  - label: calibration estimated, accel misalignment 0
    calibration: {source: estimated}
    imu: {accel: {misalignment_sigma_deg: 0}}
  - label: OTS motion noise 0.05 per deg/s
    ots: {motion_noise_per_deg_s: 0.05}
  # The paper suite's sensor model (scenarios/paper/table4.yaml).
  - label: today's defaults
    calibration: {source: estimated}
    imu: {gyro: {scale_factor_sigma: 0.01, misalignment_sigma_deg: 0.344}}
  # Table 4 alone, least squares in log space over its three entries: the rate-proportional error
  # as one equivalent gyro scale sigma (s^2 + 2 m^2 + |delta_perp|^2 is all Table 4 sees).
  - label: Table 4 fit, rate-proportional 0.13 %
    imu: {gyro: {scale_factor_sigma: 0.0013}}
  # Tables 4 and 5 together: the OTS noise growing with the marker's speed, no rate-proportional
  # error left (the fit's boundary).
  - label: Tables 4+5 fit, OTS motion noise 0.0875 per deg/s
    ots: {motion_noise_per_deg_s: 0.0875}
