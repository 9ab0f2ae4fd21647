{accelerometer_noise_density: 2e-3, accelerometer_random_walk: 3e-5, rostopic: "/x", update_rate: 1e300}
