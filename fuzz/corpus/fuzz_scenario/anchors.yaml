name: anchors
base: &b {accumulate_s: 5, window_s: 5}
occlusion: *b
hand: {path: [[0, 0.1, 0, 1], [1, 0.2, 0, 1]]}
