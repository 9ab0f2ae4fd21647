name: g
runs: 1
grid: {occlusion.accumulate_s: [1, 2], ots.latency_ms: [0, 5]}
variants:
  - {label: a, occlusion: {window_s: 3}}
  - {label: b, motion: {type: steps, steps: [[0, 0], [1, 5]]}}
