# The OTS is moved after calibration: the paper's reason for an IMU on the OTS.
name: ots_moved
description: >
  Calibration (Eq. 1, Eq. 2) with the OTS at its default place; tracking with the OTS moved to
  the side and lower. R_OI1 and R_MI2 are fixed in the bodies, so the calibration stays valid.
seed: 13
runs: 40
motion: {rest_s: 5, type: sine, amplitude_deg: 10, period_s: 5}
occlusion: {accumulate_s: 10, window_s: 10}
ots:
  placement: {position_m: [-0.80, 0.50, 1.20], look_at_m: [0, 0, 1.115]}
  calibration_placement: {position_m: [-0.965926, 0, 1.373819], look_at_m: [0, 0, 1.115]}
imu:
  gyro: {bias_step_deg_s: [0.03, -0.03, 0.03], bias_step_time_s: 5}
filters: [paper, eskf, gyro]
