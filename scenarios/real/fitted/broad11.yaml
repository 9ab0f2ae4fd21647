# Sensor models fitted to ../shared/data/broad/11_undisturbed_slow_translation_B.hdf5 by `otsimu characterise`; `include:` it from a scenario.
# Rest 24.31 s (found in the data (gyro and accelerometer still)); R_MI2 given: identity (no --calibration). Uncertainties are 1 sigma.
# not written: imu2.gyroscope_noise_density = 9.79e-05: the rest's figure, below the motion's (the disagreement's white gyro term)
# not written: imu2.gyroscope_random_walk = 4.618e-05: not resolved in 24.3 s of rest (below about 9.17e-05 rad/s^2/sqrt(Hz)); the scenario's default stays
# not written: imu2.gyro.bias_instability_deg_s = 0.006152: not seen in 24.3 s of rest (the Allan curve falls to its end); the scenario's default stays
# not written: imu2.accelerometer_random_walk = 0.0007944: not resolved in 24.3 s of rest (below about 0.00169 m/s^3/sqrt(Hz)); the scenario's default stays
# not written: imu2.gyro.bias_instability_deg_s (in motion) = 0: not resolved in motion (tau 0 s, 1 sigma range 0..0 s)
# not written: imu2.gyro.g_sensitivity_deg_s_per_g (in motion) = [0.23, 0.13, -0.3444, -0.1423, -0.1514, -0.3018, -0.03193, -0.1156, 0.3479]: K of bias = c + K f over 66 chunks of 2.5 s (rows: gyro axes, columns: force axes; the force's spread 0.37 / 0.28 / 0.15 m/s^2); the largest entry 1.1 of its sigmas, none beyond 3.5; the IMU model has no such term
# OTS spread at rest: 0.04621 deg per axis over 386 frames (the pose model's sigma is the motion fit's)
# accelerometer bias along gravity at rest: 0.01623 +- 0.00065 m/s^2 (one pose: the other axes unseen)
imu2:
  rate_hz: 250   # +- 5.814e-16 Hz (1 sigma); the recording's 285.714 Hz is not a whole number of the simulator's 1 ms truth steps: written as the nearest rate it samples, 250 Hz
  gyroscope_noise_density: 0.00109527   # +- 0.0002363 rad/s/sqrt(Hz) (1 sigma); in motion: the disagreement's white gyro term, 11.2x the rest's; more than the gyro's white noise, which its own samples in motion put at most 4.63x the rest's (second differences): an in-motion error that decorrelates within seconds
  accelerometer_noise_density: 0.00318312   # +- 1.454e-05 m/s^2/sqrt(Hz) (1 sigma); RMS of the three axes
  clock_offset_ms: 2.39349   # +- 0.07404 ms (1 sigma); IMU stamp = OTS stamp + offset; a reading averages the interval ending at its stamp
  gyro:
    turn_on_bias_deg_s: [0.212459, 0.11784, -0.233162]   # +- [0.001173, 0.001791, 0.01302] deg/s (1 sigma); mean over the rest
    turn_on_bias_sigma_deg_s: [0, 0, 0]   # the bias is measured, not drawn
    scale_factor: [0.0170484, 0.00118013, 0.00177922]   # +- [0.00257, 0.002101, 0.0007556] (1 sigma); diag(U^-1) - 1; the replays do not apply it (not applied: not observable enough (weakest rotation 0.262 rad/s RMS, needs 0.100; 1 sigma 0.099 deg and 0.26 %, needs 0.050 deg and 0.10 %; too little rotation, e.g. a translation-only recording))
    scale_factor_sigma: [0, 0, 0]   # the scale is measured, not drawn
    misalignment_sigma_deg: 0   # measured, not drawn
    nonorthogonality: [-0.00213328, 0.0006854, 0.000318792]   # +- [0.001724, 0.001151, 0.0009242] (1 sigma); U^-1's off-diagonal xy, xz, yz (the symmetric part; the mounting holds the rest); the replays do not apply it (not applied: not observable enough (weakest rotation 0.262 rad/s RMS, needs 0.100; 1 sigma 0.099 deg and 0.26 %, needs 0.050 deg and 0.10 %; too little rotation, e.g. a translation-only recording))
    bias_step_deg_s: [0.0354261, 0.0225586, -0.00985704]   # +- [0.01554, 0.006998, 0.01467] deg/s (1 sigma); the bias in motion (the motion calibration's) less the rest's; chi-square 16.0 over 3 axes
    bias_step_time_s: 24.3095   # at the rest's end
ots:
  model: pose   # pose: the noise on the reported orientation, per axis
  rate_hz: 20   # --ots-rate (the stream thinned to it)
  orientation_noise_deg: 0.0391357   # +- 0.001716 deg (1 sigma); sigma0 of the line through the rest and the speed bins
  motion_noise_per_deg_s: 0.00643667   # +- 0.0017 per deg/s (1 sigma); sigma(w) = orientation_noise_deg (1 + this |w| [deg/s])
  correlated_noise_deg: 0.0774265   # +- 0.005068 deg (1 sigma); a Gauss-Markov orientation error in motion (the gyro-OTS disagreement levels off)
  correlated_noise_tau_s: 0.210558   # its correlation time, 1 sigma range 0.145..0.305 s
occlusion:
  dropout_probability: 0   # +- 0.0004114 (1 sigma); frames missing during movement (the recording's movement column), in 0 runs of 1.0 frames on average
calibration:
  mounting_error_deg: [0.286999, 0.146341, 0.0181003]   # +- [0.0529, 0.06598, 0.09879] deg (1 sigma); Log(R_MI2 estimated * R_MI2 given^T), marker frame; the replays do not apply it (not applied: not observable enough (weakest rotation 0.262 rad/s RMS, needs 0.100; 1 sigma 0.099 deg and 0.26 %, needs 0.050 deg and 0.10 %; too little rotation, e.g. a translation-only recording))
