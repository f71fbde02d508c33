# Thesis V-B (Table IV): the simple and the slalom task with the NMPC (N = 18) and the minimal-swing
# baseline (N = 18, w_swing = 1), 4 runs each, both plants. The pre-generated baseline (N = 200, offline,
# then tracked by a time-varying LQR along the plan) is flown in-process by mavp.eval.pregen on the same plant.
name: table4
study: V-B
description: "Table IV: NMPC vs pre-generated vs minimal swing, simple and slalom task."
scenario: simple_task
seeds: 4
axes:
  - {name: task, path: scenario, values: [simple_task, slalom_task]}
  - name: method
    values: [nmpc, minimal_swing]
    sets: [{}, {planner.weights.swing: 1.0}]
overrides: {duration_s: 30}
variants: [nominal, mismatch]
