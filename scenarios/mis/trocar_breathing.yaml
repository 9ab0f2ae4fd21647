# Issue 17: as trocar.yaml with the port moving +-3 mm along the body's normal (the vertical, y_O),
# 4 s period (patient breathing). The filter models the port as a Gauss-Markov process of
# sigma = amplitude / sqrt(2) and tau = period / (2 pi) (filter.port_motion_*: derived by default).
#   otsimu trocar scenarios/mis/trocar_breathing.yaml --out out/trocar-breathing
include: trocar.yaml
target_end_rms_mm: 1.5
scene:
  breathing_amplitude_mm: 3
  breathing_period_s: 4
  breathing_dir: [0, 1, 0]
