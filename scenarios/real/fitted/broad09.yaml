# Sensor models fitted to ../shared/data/broad/09_undisturbed_fast_rotation_with_breaks_B.hdf5 by `otsimu characterise`; `include:` it from a scenario.
# Rest 29.75 s (found in the data (gyro and accelerometer still)); R_MI2 given: identity (no --calibration). Uncertainties are 1 sigma.
# not written: imu2.gyroscope_noise_density = 9.911e-05: the rest's figure, below the motion's (the disagreement's white gyro term)
# not written: imu2.gyroscope_random_walk = 3.514e-05: not resolved in 29.8 s of rest (below about 7.49e-05 rad/s^2/sqrt(Hz)); the scenario's default stays
# not written: imu2.gyro.bias_instability_deg_s = 0.004902: not seen in 29.8 s of rest (the Allan curve falls to its end); the scenario's default stays
# not written: imu2.accelerometer_random_walk = 0.001097: not resolved in 29.8 s of rest (below about 0.0016 m/s^3/sqrt(Hz)); the scenario's default stays
# not written: imu2.gyro.bias_step_deg_s = [0.009315, 0.1008, -0.06567]: the bias in motion less the rest's: chi-square 8.0 over 3 axes, within the 99 % point of none (1 sigma [0.0198, 0.0686, 0.0276] deg/s)
# not written: imu2.gyro.bias_instability_deg_s (in motion) = 0: not resolved in motion (tau 0 s, 1 sigma range 0..0 s)
# not written: imu2.gyro.g_sensitivity_deg_s_per_g (in motion) = [-0.9486, -0.04867, 0.1737, 1.025, -1.262, 1.153, 0.5065, 0.112, 0.3752]: K of bias = c + K f over 64 chunks of 2.5 s (rows: gyro axes, columns: force axes; the force's spread 1.61 / 1.61 / 2.56 m/s^2); the largest entry 4.1 of its sigmas, significant; the IMU model has no such term
# OTS spread at rest: 0.03059 deg per axis over 589 frames (the pose model's sigma is the motion fit's)
# accelerometer bias along gravity at rest: 0.01699 +- 0.00059 m/s^2 (one pose: the other axes unseen)
imu2:
  rate_hz: 250   # +- 1.471e-15 Hz (1 sigma); the recording's 285.714 Hz is not a whole number of the simulator's 1 ms truth steps: written as the nearest rate it samples, 250 Hz
  gyroscope_noise_density: 0.00253485   # +- 0.0002366 rad/s/sqrt(Hz) (1 sigma); in motion: the disagreement's white gyro term, 25.6x the rest's; more than the gyro's white noise, which its own samples in motion put at most 13.1x the rest's (second differences): an in-motion error that decorrelates within seconds
  accelerometer_noise_density: 0.00319823   # +- 9.664e-06 m/s^2/sqrt(Hz) (1 sigma); RMS of the three axes
  clock_offset_ms: 2.4026   # +- 0.01553 ms (1 sigma); IMU stamp = OTS stamp + offset; a reading averages the interval ending at its stamp
  gyro:
    turn_on_bias_deg_s: [0.201879, 0.118317, -0.230487]   # +- [0.006739, 0.0009287, 0.008806] deg/s (1 sigma); mean over the rest
    turn_on_bias_sigma_deg_s: [0, 0, 0]   # the bias is measured, not drawn
    scale_factor: [0.00357989, 0.000995796, 0.00111258]   # +- [0.0003055, 0.0002274, 0.0001565] (1 sigma); diag(U^-1) - 1
    scale_factor_sigma: [0, 0, 0]   # the scale is measured, not drawn
    misalignment_sigma_deg: 0   # measured, not drawn
    nonorthogonality: [0.000442564, -0.00236153, 0.00102605]   # +- [0.0001892, 0.0001569, 0.0001334] (1 sigma); U^-1's off-diagonal xy, xz, yz (the symmetric part; the mounting holds the rest)
ots:
  model: pose   # pose: the noise on the reported orientation, per axis
  rate_hz: 20   # --ots-rate (the stream thinned to it)
  orientation_noise_deg: 0.0211645   # +- 0.002723 deg (1 sigma); sigma0 of the line through the rest and the speed bins
  motion_noise_per_deg_s: 0.00423432   # +- 0.001124 per deg/s (1 sigma); sigma(w) = orientation_noise_deg (1 + this |w| [deg/s])
  correlated_noise_deg: 0.0665289   # +- 0.00834 deg (1 sigma); a Gauss-Markov orientation error in motion (the gyro-OTS disagreement levels off)
  correlated_noise_tau_s: 0.0781465   # its correlation time, 1 sigma range 0.061..0.128 s
occlusion:
  dropout_probability: 0   # +- 0.0004747 (1 sigma); frames missing during movement (the recording's movement column), in 0 runs of 1.0 frames on average
calibration:
  mounting_error_deg: [0.155149, 0.0482148, 0.0913842]   # +- [0.007643, 0.008993, 0.01084] deg (1 sigma); Log(R_MI2 estimated * R_MI2 given^T), marker frame
