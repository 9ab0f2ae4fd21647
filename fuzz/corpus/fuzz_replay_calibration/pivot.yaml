tip_offset_mm: [1.5, -2.25, 180.125]
pivot_point_mm: [10, 20, 30]
rms_residual_mm: 0.3
