rest_s: 2
q_MI2: [1, 0, 0, 0]
