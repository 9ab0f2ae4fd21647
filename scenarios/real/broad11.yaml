# The digital twin of BROAD trial 11 (slow translations, no rotation; ../shared/data/broad): the trial's own
# optical trajectory replayed in the hand-held rig (motion.type: recorded) with the sensor models
# `otsimu characterise` fitted to the trial (fitted/broad11.yaml). `otsimu twin` draws it `runs`
# times and replays every draw as the real trial is replayed (README, "The twin of a real rig"):
#   otsimu twin scenarios/real/broad11.yaml scenarios/real/broad11_paper_sensors.yaml \
#     --ots-rate 20 --rest auto --windows 5:5:10 --filter eskf,paper,gyro --out out/twin11
# Regenerate the fragment with
#   otsimu characterise --hdf5 ../shared/data/broad/11_undisturbed_slow_translation_B.hdf5 --rest auto --ots-rate 20 --out DIR
name: broad11_twin
description: BROAD trial 11's motion with the sensor models fitted to it
include: fitted/broad11.yaml
seed: 111
runs: 50
motion:
  type: recorded
  hdf5: ../../../shared/data/broad/11_undisturbed_slow_translation_B.hdf5
  rest_s: 20   # the bench's own rest (the replays find theirs in the data)
# The trial's rates: both streams at 285.714 Hz (the recorded motion's truth step divides the
# period; the fragment's 250 Hz is for the stage's 1 ms steps). The replays thin the OTS to 20 Hz.
imu1: {rate_hz: 285.714}
imu2:
  rate_hz: 285.714
  # The rig's ranges, not the EBIMU-class 500 deg/s and 4 g: the real gyro reads up to 1194 deg/s
  # per axis on trial 09 (3 g on the accelerometer) without clipping.
  gyro: {range_deg_s: 2000}
  accel: {range_m_s2: 156.9}
  # The gyro's white noise while the instrument moves: 0.1060 deg/s/sqrt(Hz), what the motion
  # calibration finds in the residuals' growth with the interval (characterise.json,
  # motion_calibration.ots_noise.gyro_noise_density_deg_s_sqrt_hz), many times the density at rest
  # that the fragment gives. The simulator's IMU has one white noise, so the twin takes the one the
  # windows see; the variant below keeps the rest's and shows what that misses.
  gyroscope_noise_density: 0.00185
ots: {rate_hz: 285.714, enforce_volume: false}
occlusion: {schedule_window: false}   # the replays withhold their own windows
calibration: {source: truth}
filters: [eskf, paper, gyro]
variants:
  - label: fitted, gyro noise in motion
  - label: fitted, gyro noise at rest
    imu2: {gyroscope_noise_density: 9.79018e-05}
