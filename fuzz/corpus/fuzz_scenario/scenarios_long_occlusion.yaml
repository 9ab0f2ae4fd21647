# A long occlusion of 30 s after 20 s of accumulation, the stage at rest while occluded.
name: long_occlusion
description: >
  How far the estimate drifts in 30 s without the OTS: 20 s of visible 10 deg / 5 s sine, then
  30 s occluded with the stage at rest. The tip error is reported for a 300 mm instrument.
seed: 14
runs: 40
motion: {rest_s: 5, type: sine, amplitude_deg: 10, period_s: 5, moving_during_occlusion: false}
occlusion: {accumulate_s: 20, window_s: 30}
imu:
  gyro: {bias_step_deg_s: [0.03, -0.03, 0.03], bias_step_time_s: 5}
filters: [paper, eskf, gyro]
