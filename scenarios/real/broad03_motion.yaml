# The motion of BROAD trial 03 (slow rotations, ../shared/data/broad) replayed in the hand-held
# rig: the marker follows the trial's full-rate optical poses, smoothed by a cubic spline with
# knots every 25 ms, and the simulated IMU2 reads the rates and specific force of that motion.
# This file shows the motion keys only (scenarios/README.md, "Recorded motion"); the twin
# scenarios add the fitted sensor models and the real replay's windows.
name: broad03_motion
description: BROAD trial 03's optical trajectory as the simulated motion
seed: 1
runs: 1
motion:
  type: recorded
  hdf5: ../../../shared/data/broad/03_undisturbed_slow_rotation_C.hdf5
  hdf5_layout: broad
  knot_s: 0.025
  rest_s: 30            # the trial rests until 45.7 s
# The trial's rates: IMU and tracker at 285.714 Hz (both IMUs at one rate: the truth step must
# divide both periods).
imu: {rate_hz: 285.714}
ots: {rate_hz: 285.714, enforce_volume: false}
occlusion: {accumulate_s: 60, window_s: 10}
calibration: {source: truth}
filters: [eskf, gyro]
