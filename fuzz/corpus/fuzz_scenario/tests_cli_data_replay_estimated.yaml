# replay_short with the calibration estimated per run (as the bench does by default), on a short
# pose sequence: `otsimu calibrate --run 0` writes that run's calibration, which
# `otsimu replay --calibration` reads, so the replay is given what the bench gave its filters.
include: replay_short.yaml
name: replay_estimated
calibration:
  source: estimated
  poses: 12
