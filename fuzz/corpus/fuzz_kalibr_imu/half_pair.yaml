accelerometer_noise_density: 0.002
