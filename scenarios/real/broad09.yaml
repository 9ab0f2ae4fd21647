# The digital twin of BROAD trial 09 (fast rotations with three 10 s breaks; ../shared/data/broad): the trial's own
# optical trajectory replayed in the hand-held rig (motion.type: recorded) with the sensor models
# `otsimu characterise` fitted to the trial (fitted/broad09.yaml). `otsimu twin` draws it `runs`
# times and replays every draw as the real trial is replayed (README, "The twin of a real rig"):
#   otsimu twin scenarios/real/broad09.yaml scenarios/real/broad09_paper_sensors.yaml \
#     --ots-rate 20 --rest auto --windows 5:5:10 --filter eskf,paper,gyro --out out/twin09
# Regenerate the fragment with
#   otsimu characterise --hdf5 ../shared/data/broad/09_undisturbed_fast_rotation_with_breaks_B.hdf5 --rest auto --ots-rate 20 --out DIR
name: broad09_twin
description: BROAD trial 09's motion with the sensor models fitted to it
include: fitted/broad09.yaml
seed: 109
runs: 50
motion:
  type: recorded
  hdf5: ../../../shared/data/broad/09_undisturbed_fast_rotation_with_breaks_B.hdf5
  rest_s: 25   # the bench's own rest (the replays find theirs in the data)
# The trial's rates: both streams at 285.714 Hz (the recorded motion's truth step divides the
# period; the fragment's 250 Hz is for the stage's 1 ms steps). The replays thin the OTS to 20 Hz.
imu1: {rate_hz: 285.714}
imu2:
  rate_hz: 285.714
  # The rig's ranges, not the EBIMU-class 500 deg/s and 4 g: the real gyro reads up to 1194 deg/s
  # per axis on trial 09 (3 g on the accelerometer) without clipping.
  gyro: {range_deg_s: 2000}
  accel: {range_m_s2: 156.9}
ots: {rate_hz: 285.714, enforce_volume: false}
occlusion: {schedule_window: false}   # the replays withhold their own windows
calibration: {source: truth}
filters: [eskf, paper, gyro]
# The fragment holds what the trial shows in motion (characterise.json "disagreement_in_motion":
# the gyro-OTS disagreement over 0.05 to 25 s): the OTS's time-correlated error, the gyro's white
# noise where the motion's is above the rest's, and the bias change since the rest. The second
# variant takes those three out, keeping the rest's noise and the motion calibration's mounting,
# scale and non-orthogonality, and so says what they are worth.
variants:
  - label: fitted
  - label: fitted without the motion's noise
    imu2:
      gyroscope_noise_density: 9.9114e-05
      gyro: {bias_step_deg_s: 0}
    ots: {correlated_noise_deg: 0}
