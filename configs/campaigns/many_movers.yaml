# Thesis V-A2 (Fig. 9): n_o = 2, 4, 6, 8 random dynamic obstacles, N = 18, no steering, 16 runs per case.
name: many_movers
study: V-A2
description: "Random dynamic obstacles: solve time and time-to-goal against their number."
scenario: many_movers
seeds: 16
axes:
  - {name: n_o, path: random_obstacles.count, values: [2, 4, 6, 8]}
variants: [nominal, mismatch]
