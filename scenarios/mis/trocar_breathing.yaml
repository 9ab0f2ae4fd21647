# Issue 17: as trocar.yaml with the port moving +-3 mm along the body's normal (the vertical, y_O),
# 4 s period (patient breathing). The filter fits the breathing while the marker is seen (a sine at
# the breathing period through the shaft lines: c0 and two amplitudes, with their covariance) and
# carries the amplitudes as states while it is hidden (filter.port_motion_periodic; false: the port
# as a Gauss-Markov process of sigma = amplitude / sqrt(2), tau = period / (2 pi)).
#   otsimu trocar scenarios/mis/trocar_breathing.yaml --out out/trocar-breathing
include: trocar.yaml
target_end_rms_mm: 1.5
scene:
  breathing_amplitude_mm: 3
  breathing_period_s: 4
  breathing_dir: [0, 1, 0]
filter: {port_motion_periodic: true}
