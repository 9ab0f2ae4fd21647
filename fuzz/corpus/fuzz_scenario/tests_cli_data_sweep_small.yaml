# A small tracking scenario for the sweep / shard / merge tests (tests/cli/shard_merge.sh): the
# truth calibration and short phases keep a run cheap; two variants so that shards split both
# across and within variants.
name: sweep_small
seed: 5
runs: 3
calibration:
  source: truth
motion:
  rest_s: 2
  type: sine
  amplitude_deg: 10
  period_s: 4
ots:
  model: pose
  orientation_noise_deg: 0.12
occlusion:
  accumulate_s: 4
  window_s: 3
filters: [eskf, gyro]
variants:
  - label: window 3 s
  - label: window 5 s
    occlusion: {window_s: 5}
