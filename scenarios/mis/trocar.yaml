# Issue 17: the instrument's tip through occlusion with a trocar port constraint (docs/trocar.md).
# An analytic hand-held motion about a fixed port: 10 s seen by the OTS, then 5 s hidden while the
# surgeon keeps pivoting (+-15 deg in two directions), rolling and inserting (50-150 mm, 6 s period).
# The project's default IMU (MPU-9250-class: 300 ug/sqrt(Hz), 1 % scale, 6 mrad misalignment).
#   otsimu trocar scenarios/mis/trocar.yaml --out out/trocar
seed: 17
runs: 50
visible_s: 10
occluded_s: 5
target_end_rms_mm: 1.0
target_port_mm: 0.5
scene:
  port_mm: [0, 150, 1000]
  pivot_amplitude_deg: 15
  insertion_min_mm: 50
  insertion_max_mm: 150
  insertion_period_s: 6
ots:
  model: pose
