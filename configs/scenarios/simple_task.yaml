# Thesis V-B "simple task" (Table IV) = Appendix K's task, also the V-C robustness task:
# (-1.5, 0, 1) -> (1.5, 0, 1) around a thin obstacle at (0, 0) "of infinite height". Ours (the thesis gives
# no size): a 0.1 x 0.1 m pole from floor to ceiling (2.6 m); its S_o has a 0.29 m horizontal semi-axis and
# covers the whole height. N = 18, default weights, no steering.
name: simple_task
description: "Thesis V-B simple task / Appendix K: around a thin floor-to-ceiling pole at (0, 0)."
duration_s: 20
seed: 0
start_enu_m: [-1.5, 0.0, 1.0]
goal: {kind: point, point_m: [1.5, 0.0, 1.0]}
obstacles:
  - {name: pole, kind: static, size_m: [0.1, 0.1, 2.6], position_m: [0.0, 0.0, 1.3]}
planner: {horizon: 18}
end: {hold_at_goal_s: 1.0, land: false}
