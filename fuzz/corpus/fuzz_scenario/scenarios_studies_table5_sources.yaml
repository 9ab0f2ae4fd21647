# Which modelled error source makes faster motion diverge faster (the paper's Table 5)?
# Each variant switches one source on alone, at the fastest (2 s) and slowest (6 s) period of
# Table 5; everything else is ideal apart from the white noise and the bias random walk. The
# answer is read off the rate column, not forced: nothing here is tuned to the paper's figures.
name: table5_sources
description: >
  Table 5's motion (10 deg sine, 10 s visible, 10 s occluded while moving) with the gyro's
  systematic errors, the OTS latency and the calibration error switched on one at a time.
seed: 55
runs: 30
motion:
  rest_s: 5
  type: sine
  amplitude_deg: 10
  period_s: 2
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
    quantisation_deg_s: 0
filters: [paper, eskf, gyro]
variants:
  - label: none, period 2 s
  - label: none, period 6 s
    motion: {period_s: 6}
  - label: gyro scale 1 %, period 2 s
    imu: {gyro: {scale_factor_sigma: 0.01}}
  - label: gyro scale 1 %, period 6 s
    motion: {period_s: 6}
    imu: {gyro: {scale_factor_sigma: 0.01}}
  - label: gyro misalignment 6 mrad, period 2 s
    imu: {gyro: {misalignment_sigma_deg: 0.344}}
  - label: gyro misalignment 6 mrad, period 6 s
    motion: {period_s: 6}
    imu: {gyro: {misalignment_sigma_deg: 0.344}}
  - label: OTS latency 30 ms, period 2 s
    ots: {latency_ms: 30}
  - label: OTS latency 30 ms, period 6 s
    motion: {period_s: 6}
    ots: {latency_ms: 30}
  - label: calibration estimated, period 2 s
    calibration: {source: estimated}
  - label: calibration estimated, period 6 s
    motion: {period_s: 6}
    calibration: {source: estimated}
