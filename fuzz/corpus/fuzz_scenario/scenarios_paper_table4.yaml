# Paper Table 4: rate of divergence against how long the gyro bias was accumulated while visible.
name: table4
description: >
  10 deg / 5 s sine of the rotation stage. After the start-up rest and 5, 10 or 20 s of visible
  motion the marker is occluded for 10 s with the stage at rest; the divergence rate is the slope of the least-squares
  line through the orientation error over that window.
seed: 4
runs: 60
motion:
  rest_s: 5
  type: sine
  amplitude_deg: 10
  period_s: 5
  # The paper's Table 4 experiment: the bias is accumulated while the stage moves; the marker is
  # then lost with the stage at rest (Table 5 is the moving case).
  moving_during_occlusion: false
occlusion:
  accumulate_s: 10
  window_s: 10
imu:
  gyro:
    # The gyro bias drifted since the start-up rest (temperature, shock: the paper's reason for
    # estimating it while tracking). A step of 0.03 deg/s per axis when the motion starts; the
    # `gyro` baseline keeps the start-up value, the fusion filters must find the new one.
    bias_step_deg_s: [0.03, -0.03, 0.03]
    bias_step_time_s: 5
filters: [paper, eskf, gyro]
paper:
  table: "4"
  what: divergence rate [deg/s]
  values: [0.018, 0.0045, 0.0033]
variants:
  - label: accumulated 5 s
    occlusion: {accumulate_s: 5}
  - label: accumulated 10 s
    occlusion: {accumulate_s: 10}
  - label: accumulated 20 s
    occlusion: {accumulate_s: 20}
