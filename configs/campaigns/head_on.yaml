# Thesis V-A1 (Fig. 7): N = 10..26 step 4, steering off/on (n_d = 8), 16 runs per case, both plants.
name: head_on
study: V-A1
description: "Head-on swap: solve time, time-to-goal and violations against N, steering off and on."
scenario: head_on
seeds: 16
axes:
  - {name: N, path: planner.horizon, values: [10, 14, 18, 22, 26]}
  - {name: steering, path: planner.steering.enabled, values: [false, true]}
variants: [nominal, mismatch]
