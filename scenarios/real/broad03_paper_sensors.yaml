# BROAD trial 03's motion with the project's default sensor models (the paper's rig: no clock
# offset, no mounting error, the EBIMU-class gyro, OTS noise that does not grow with speed):
# what the twin predicts without the real rig's error sources (scenarios/real/broad03.yaml has them).
name: broad03_paper_sensors
description: BROAD trial 03's motion with the default (paper) sensor models
seed: 103
runs: 50
motion:
  type: recorded
  hdf5: ../../../shared/data/broad/03_undisturbed_slow_rotation_C.hdf5
  rest_s: 30   # the bench's own rest (the replays find theirs in the data)
# The trial's rates: both streams at 285.714 Hz (the recorded motion's truth step divides the
# period; the fragment's 250 Hz is for the stage's 1 ms steps). The replays thin the OTS to 20 Hz.
imu1: {rate_hz: 285.714}
imu2:
  rate_hz: 285.714
  # The rig's ranges, not the EBIMU-class 500 deg/s and 4 g: the real gyro reads up to 1194 deg/s
  # per axis on trial 09 (3 g on the accelerometer) without clipping.
  gyro: {range_deg_s: 2000}
  accel: {range_m_s2: 156.9}
ots: {rate_hz: 285.714, enforce_volume: false, model: pose}
occlusion: {schedule_window: false}   # the replays withhold their own windows
calibration: {source: truth}
filters: [eskf, paper, gyro]
