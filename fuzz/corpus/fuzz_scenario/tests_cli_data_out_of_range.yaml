name: out_of_range
motion:
  amplitude_deg: -3
