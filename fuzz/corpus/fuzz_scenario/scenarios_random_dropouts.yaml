# Random drop-outs of OTS frames on top of the measured window.
name: random_dropouts
description: >
  As table4's 10 s case with the stage moving throughout, and 20 % of the OTS frames lost at
  random while the marker is in view (reflections, partial occlusions).
seed: 12
runs: 40
motion: {rest_s: 5, type: sine, amplitude_deg: 10, period_s: 5}
occlusion: {accumulate_s: 10, window_s: 10, dropout_probability: 0.2}
imu:
  gyro: {bias_step_deg_s: [0.03, -0.03, 0.03], bias_step_time_s: 5}
filters: [paper, eskf, gyro]
