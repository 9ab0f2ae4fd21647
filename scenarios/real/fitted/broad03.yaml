# Sensor models fitted to ../shared/data/broad/03_undisturbed_slow_rotation_C.hdf5 by `otsimu characterise`; `include:` it from a scenario.
# Rest 45.50 s (found in the data (gyro and accelerometer still)); R_MI2 given: identity (no --calibration). Uncertainties are 1 sigma.
# not written: imu2.gyroscope_noise_density = 0.0001077: the rest's figure, below the motion's (the disagreement's white gyro term)
# not written: imu2.gyroscope_random_walk = 1.915e-05: not resolved in 45.5 s of rest (below about 4.38e-05 rad/s^2/sqrt(Hz)); the scenario's default stays
# not written: imu2.gyro.bias_instability_deg_s = 0.004283: not seen in 45.5 s of rest (the Allan curve falls to its end); the scenario's default stays
# not written: imu2.accelerometer_random_walk = 0.0005811: not resolved in 45.5 s of rest (below about 0.000861 m/s^3/sqrt(Hz)); the scenario's default stays
# not written: imu2.gyro.bias_instability_deg_s (in motion) = 0: not resolved in motion (tau 0 s, 1 sigma range 0..0 s)
# not written: imu2.gyro.g_sensitivity_deg_s_per_g (in motion) = [0.07032, 0.09009, 0.01589, -0.0131, 0.08808, 0.01438, -0.06192, 0.0003334, 0.03023]: K of bias = c + K f over 63 chunks of 2.5 s (rows: gyro axes, columns: force axes; the force's spread 2.18 / 2.12 / 5.44 m/s^2); the largest entry 2.3 of its sigmas, none beyond 3.5; the IMU model has no such term
# OTS spread at rest: 0.01886 deg per axis over 693 frames (the pose model's sigma is the motion fit's)
# accelerometer bias along gravity at rest: 0.04425 +- 0.00046 m/s^2 (one pose: the other axes unseen)
imu2:
  rate_hz: 250   # +- 5.375e-16 Hz (1 sigma); the recording's 285.714 Hz is not a whole number of the simulator's 1 ms truth steps: written as the nearest rate it samples, 250 Hz
  gyroscope_noise_density: 0.000940356   # +- 0.0001686 rad/s/sqrt(Hz) (1 sigma); in motion: the disagreement's white gyro term, 8.74x the rest's
  accelerometer_noise_density: 0.00312725   # +- 1.017e-05 m/s^2/sqrt(Hz) (1 sigma); RMS of the three axes
  clock_offset_ms: 2.41413   # +- 0.2383 ms (1 sigma); IMU stamp = OTS stamp + offset; a reading averages the interval ending at its stamp
  gyro:
    turn_on_bias_deg_s: [0.499318, -0.186106, -0.248702]   # +- [0.005296, 0.003735, 0.003912] deg/s (1 sigma); mean over the rest
    turn_on_bias_sigma_deg_s: [0, 0, 0]   # the bias is measured, not drawn
    scale_factor: [-0.00132348, -0.000837565, -0.00148542]   # +- [0.0004037, 0.0004089, 0.0002873] (1 sigma); diag(U^-1) - 1
    scale_factor_sigma: [0, 0, 0]   # the scale is measured, not drawn
    misalignment_sigma_deg: 0   # measured, not drawn
    nonorthogonality: [0.00013911, 0.000138, 0.00139828]   # +- [0.0003205, 0.0004144, 0.0003087] (1 sigma); U^-1's off-diagonal xy, xz, yz (the symmetric part; the mounting holds the rest)
    bias_step_deg_s: [0.00293509, -0.0183966, -0.034618]   # +- [0.0115, 0.007664, 0.012] deg/s (1 sigma); the bias in motion (the motion calibration's) less the rest's; chi-square 14.2 over 3 axes
    bias_step_time_s: 45.4965   # at the rest's end
ots:
  model: pose   # pose: the noise on the reported orientation, per axis
  rate_hz: 20   # --ots-rate (the stream thinned to it)
  orientation_noise_deg: 0.00962983   # +- 0.0005441 deg (1 sigma); sigma0 of the line through the rest and the speed bins
  motion_noise_per_deg_s: 0.0117877   # +- 0.001357 per deg/s (1 sigma); sigma(w) = orientation_noise_deg (1 + this |w| [deg/s])
  correlated_noise_deg: 0.0449708   # +- 0.005126 deg (1 sigma); a Gauss-Markov orientation error in motion (the gyro-OTS disagreement levels off)
  correlated_noise_tau_s: 0.442782   # its correlation time, 1 sigma range 0.238..0.823 s
occlusion:
  dropout_probability: 0   # +- 0.0004155 (1 sigma); frames missing during movement (the recording's movement column), in 0 runs of 1.0 frames on average
calibration:
  mounting_error_deg: [-0.128812, -0.048809, -0.158585]   # +- [0.01768, 0.02375, 0.01836] deg (1 sigma); Log(R_MI2 estimated * R_MI2 given^T), marker frame
