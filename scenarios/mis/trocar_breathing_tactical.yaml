# Issue 17: the breathing port (trocar_breathing.yaml) with the tactical-grade IMU of
# trocar_tactical.yaml; the breathing fitted and followed as there.
#   otsimu trocar scenarios/mis/trocar_breathing_tactical.yaml --out out/trocar-breathing-tactical
include: trocar_tactical.yaml
target_end_rms_mm: 1.5
scene:
  breathing_amplitude_mm: 3
  breathing_period_s: 4
  breathing_dir: [0, 1, 0]
filter: {port_motion_periodic: true}
