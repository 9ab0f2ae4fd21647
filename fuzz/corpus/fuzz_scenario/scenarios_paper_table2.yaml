# Paper Table 2: accelerometer RMS error |a| - g0 before and after DC bias removal (Eq. 1).
name: table2
description: >
  60 static poses of the marker (tilt cradle and platter), each settled and then recorded; the
  accelerometer DC bias of both IMUs is the centre of the sphere fitted to the pose means.
experiment: calibration
seed: 2
runs: 10
calibration:
  poses: 60
  settle_s: 1.0
  record_s: 2.0
  model: sphere
paper:
  table: "2"
  what: accelerometer RMS error [g0], before / after
  values: [0.0695, 0.0091]
