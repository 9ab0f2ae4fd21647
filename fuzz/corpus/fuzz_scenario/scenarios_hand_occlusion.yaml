# Line-of-sight occlusion: a hand passes between the OTS and the marker.
name: hand_occlusion
description: >
  The stage turns a 10 deg / 5 s sine; at 15 s a hand moves into the line of sight halfway between
  the OTS and the marker and stays for 10 s. The OTS reports the marker only while at least three
  spheres are seen from both lenses (ray casts), so the occlusion comes from geometry, not from a
  schedule; the measured window is the same 10 s.
seed: 11
runs: 40
motion: {rest_s: 5, type: sine, amplitude_deg: 10, period_s: 5}
occlusion:
  accumulate_s: 10
  window_s: 10
  line_of_sight: true
  schedule_window: false  # only the hand hides the marker
hand:
  path:
    - {t_s: 0, position_m: [-0.48, 0.6, 1.245]}
    - {t_s: 14.6, position_m: [-0.48, 0.6, 1.245]}
    - {t_s: 15.0, position_m: [-0.48, 0.0, 1.245]}
    - {t_s: 25.0, position_m: [-0.48, 0.0, 1.245]}
    - {t_s: 25.4, position_m: [-0.48, -0.6, 1.245]}
filters: [paper, eskf, gyro]
