name: typo
occlusion:
  acumulate_s: 5
