# Thesis V-B (Table IV): the simple and the slalom task with the NMPC (N = 18) and the minimal-swing
# baseline (N = 18, w_swing = 1), 4 runs each, both plants. The pre-generated baseline (N = 200, offline,
# then tracked by a time-varying LQR along the plan) is flown in-process by mavp.eval.pregen on the same plant.
# The thesis' "p_start" of eq 28 reads two ways: where the flight began (ours, the NMPC's) or the horizon's
# first state; the minimal-swing baseline is flown both ways (with the first it circles the goal).
name: table4
study: V-B
description: "Table IV: NMPC vs pre-generated vs minimal swing, simple and slalom task."
scenario: simple_task
seeds: 4
axes:
  - {name: task, path: scenario, values: [simple_task, slalom_task]}
  - name: method                  # minimal_swing_horizon: the same with eq 28's p_start read as the plan's
    values: [nmpc, minimal_swing, minimal_swing_horizon, nmpc_climb, nmpc_literal, nmpc_h2]  # first state
    sets: [{}, {planner.weights.swing: 1.0},                 # (planner nav_scale_from: horizon); nmpc_climb: the
           {planner.weights.swing: 1.0, planner.nav_scale_from: horizon},  # NMPC with the climb-rate command's
           {planner.weights.climb_input: 0.001},             # own input weight (ours); nmpc_literal: the defaults
           {planner.nav_height_length_m: null, onboard.estimator: default,  # before session 19 (eq 28's height
            failsafe.takeoff_settle_distance_m: null},  # error over the task's length, the bench-matched
           {planner.nav_height_length_m: 2.0}]  # estimator, the task started once the hover is at rest, wherever
                                  # the wind took it); nmpc_h2: eq 28's height error over 2 m instead of the
                                  # default 1 m (session 23). Session 18 flew today's defaults as "nmpc_flight".
overrides: {duration_s: 30}
variants: [nominal, mismatch]
