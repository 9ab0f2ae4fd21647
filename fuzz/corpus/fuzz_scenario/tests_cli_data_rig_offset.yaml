# A rig with a real rig's errors (scenarios/README.md): IMU2's stamps 6 ms late against the OTS,
# and a 0.37 deg mounting error the calibration left; tests/cli/replay_rig_offset.sh checks that
# `otsimu replay` finds the offset from a simulated recording of it.
name: rig_offset
seed: 5
runs: 1
calibration:
  source: truth
  mounting_error_deg: [0.3, -0.2, 0.1]
motion:
  rest_s: 3
  type: sine
  amplitude_deg: 30
  period_s: 2
ots:
  model: pose
  orientation_noise_deg: 0.05
  latency_ms: 0
occlusion:
  accumulate_s: 20
  window_s: 4
imu2:
  clock_offset_ms: 6
filters: [eskf, gyro]
