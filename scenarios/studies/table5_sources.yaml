# Which modelled error source makes faster motion diverge faster (the paper's Table 5)?
# Each variant switches one source on alone, at the fastest (2 s) and slowest (6 s) period of
# Table 5; everything else is ideal apart from the white noise and the bias random walk. The
# answer is read off the rate column, not forced: nothing in the first block is tuned to the
# paper's figures. The second block (issue 13, docs/tables_revisited.md) adds the real-rig sources
# and the magnitudes fitted to the paper's Tables 4 and 5, at all three periods.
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
  - label: none, period 4 s
    motion: {period_s: 4}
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
  # Real-rig sources (issue 13): the OTS noise growing with the marker's angular speed (motion
  # blur; BROAD's hand-held optics show about 0.05 per deg/s) and an IMU-OTS clock offset.
  - label: OTS motion noise 0.05 per deg/s, period 2 s
    ots: {motion_noise_per_deg_s: 0.05}
  - label: OTS motion noise 0.05 per deg/s, period 4 s
    motion: {period_s: 4}
    ots: {motion_noise_per_deg_s: 0.05}
  - label: OTS motion noise 0.05 per deg/s, period 6 s
    motion: {period_s: 6}
    ots: {motion_noise_per_deg_s: 0.05}
  - label: clock offset 10 ms, period 2 s
    imu: {clock_offset_ms: 10}
  - label: clock offset 10 ms, period 6 s
    motion: {period_s: 6}
    imu: {clock_offset_ms: 10}
  # The magnitudes fitted in docs/tables_revisited.md: Table 4 alone (the rate-proportional error,
  # as one equivalent gyro scale sigma), and Tables 4 and 5 together (the OTS motion noise).
  - label: Table 4 fit rate-proportional 0.13 %, period 2 s
    imu: {gyro: {scale_factor_sigma: 0.0013}}
  - label: Table 4 fit rate-proportional 0.13 %, period 4 s
    motion: {period_s: 4}
    imu: {gyro: {scale_factor_sigma: 0.0013}}
  - label: Table 4 fit rate-proportional 0.13 %, period 6 s
    motion: {period_s: 6}
    imu: {gyro: {scale_factor_sigma: 0.0013}}
  - label: Tables 4+5 fit OTS motion noise 0.0875 per deg/s, period 2 s
    ots: {motion_noise_per_deg_s: 0.0875}
  - label: Tables 4+5 fit OTS motion noise 0.0875 per deg/s, period 4 s
    motion: {period_s: 4}
    ots: {motion_noise_per_deg_s: 0.0875}
  - label: Tables 4+5 fit OTS motion noise 0.0875 per deg/s, period 6 s
    motion: {period_s: 6}
    ots: {motion_noise_per_deg_s: 0.0875}
