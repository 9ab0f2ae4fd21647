rest_s: 2
q_MI2_wxyz: [0.9999, 0.01, 0, 0]
q_OI1_wxyz: [1, 0, 0, 0]
q_OI1_fully_observable: false
accel_bias_I1_m_s2: [0.01, -0.02, 0.03]
accel_bias_I2_m_s2: [0, 0, 0]
tip_offset_mm: [0, 0, 300]
instrument_length_mm: 300
ots_orientation_sigma_deg: 0.1
