# Paper Table 5: divergence after 10 s of accumulation while the stage keeps moving, by period.
name: table5
description: >
  10 deg sine of period 2, 4 or 6 s. After the start-up rest and 10 s of visible motion the
  marker is occluded for 10 s while the stage keeps moving.
seed: 5
runs: 60
motion:
  rest_s: 5
  type: sine
  amplitude_deg: 10
  period_s: 4
occlusion:
  accumulate_s: 10
  window_s: 10
imu:
  gyro:
    # Drift since the start-up rest, as in table4.yaml.
    bias_step_deg_s: [0.03, -0.03, 0.03]
    bias_step_time_s: 5
filters: [paper, eskf, gyro]
paper:
  table: "5"
  what: divergence rate [deg/s]
  values: [0.0193, 0.0168, 0.0036]
variants:
  - label: period 2 s
    motion: {period_s: 2}
  - label: period 4 s
    motion: {period_s: 4}
  - label: period 6 s
    motion: {period_s: 6}
