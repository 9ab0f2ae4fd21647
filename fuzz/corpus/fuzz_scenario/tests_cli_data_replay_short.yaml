# A short tracking run for the replay tests (tests/bench/replay_test.cpp, ctest cli.replay*):
# `otsimu simulate` writes it, `otsimu replay` reads it back. The truth calibration (as the
# replay is given it from the simulator), pose-model OTS noise (so its covariance needs no
# marker geometry), 20 ms of OTS latency (arrival order must survive the round trip).
name: replay_short
seed: 3
runs: 1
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
  latency_ms: 20
occlusion:
  accumulate_s: 6
  window_s: 4
imu:
  gyro:
    bias_step_deg_s: [0.03, -0.03, 0.03]
    bias_step_time_s: 2
filters: [paper, eskf, gyro]
