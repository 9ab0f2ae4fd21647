# Issue 17: as trocar.yaml with a better IMU (docs/trocar.md, "Which IMU"): an accelerometer of
# 20 ug/sqrt(Hz) with 100 ppm scale and 0.1 mrad misalignment, a gyro of 0.001 deg/s/sqrt(Hz) with
# 100 ppm scale (a tactical-grade unit, e.g. the ADIS1649x / HG1120 class).
#   otsimu trocar scenarios/mis/trocar_tactical.yaml --out out/trocar-tactical
include: trocar.yaml
imu:
  gyroscope_noise_density: 1.745e-5
  accelerometer_noise_density: 1.96e-4
  accelerometer_random_walk: 4.0e-5
  gyro:
    scale_factor_sigma: 1.0e-4
    misalignment_sigma_deg: 0.006
  accel:
    scale_factor_sigma: 1.0e-4
    misalignment_sigma_deg: 0.006
    turn_on_bias_sigma_m_s2: 0.02
    bias_instability_m_s2: 5.0e-5
