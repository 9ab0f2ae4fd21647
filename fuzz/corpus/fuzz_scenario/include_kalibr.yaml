name: inc
include: base.yaml
imu2: {kalibr: imu.yaml, gyroscope_random_walk: 3e-6}
runs: 2
#=== base.yaml
description: a base
occlusion: {accumulate_s: 5, window_s: 5}
filters: [{name: eskf}]
#=== imu.yaml
accelerometer_noise_density: 0.002
accelerometer_random_walk: 3.0e-5
gyroscope_noise_density: 1.7e-4
gyroscope_random_walk: 2.0e-6
update_rate: 200.0
