gyroscope_noise_density: 0.0001
gyroscope_random_walk: 1e-06
update_rate: 100
