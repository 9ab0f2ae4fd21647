# synthetic.yaml with the eskf deliberately mis-tuned: the process noise (gyro white noise and
# bias random walk) 100x too large, the OTS noise 100x too small. `otsimu tune` started here must
# find its way back to the covariances derived by formula (the test in tests/bench/tune_test.cpp
# and the README's example).
include: synthetic.yaml
name: mistuned
tuning:
  eskf:
    gyro_noise_scale: 100
    gyro_bias_rw_scale: 100
    ots_orientation_scale: 0.01
