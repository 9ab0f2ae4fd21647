# Paper Table 3: gravity residual between the two IMUs after axis alignment (Eq. 2).
name: table3
description: >
  The same 60-pose sequence as table2.yaml; after bias removal, R_MI2 and R_OI1 are fitted so
  that R_OI1 a_I1 = R_OM R_MI2 a_I2 (Eq. 2); the residual's per-axis mean and RMS are reported.
experiment: calibration
seed: 3
runs: 10
calibration:
  poses: 60
  settle_s: 1.0
  record_s: 2.0
  model: sphere
paper:
  table: "3"
  what: gravity residual [g0], mean x/y/z then RMS x/y/z
  values: [0.0016, 0.0017, -0.0029, 0.0071, 0.0074, 0.0112]
