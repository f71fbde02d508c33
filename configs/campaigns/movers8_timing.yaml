# Issue 6 target: the 16-run, 8-obstacle campaign (mismatch on) under 10 minutes on this machine (2 jobs).
name: movers8_timing
study: V-A2
description: "16 runs among 8 random dynamic obstacles, mismatched plant: wall time of the campaign."
scenario: many_movers
seeds: 16
axes:
  - {name: n_o, path: random_obstacles.count, values: [8]}
variants: [mismatch]
