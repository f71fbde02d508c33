# Thesis V-B "difficult task" (Table IV): a slalom. The thesis gives no layout; ours: (-2.5, 0, 1) ->
# (2.5, 0, 1) through three gates at x = -1.25, 0, 1.25. Each gate is a thin floor-to-ceiling pole
# (0.1 x 0.1 x 2.6 m) near the centre line plus a 1 m wide panel (0.1 x 1.0 x 2.6 m) against the opposite wall;
# their S_o ellipsoids (beta_o = 0.2) overlap, so the only way through is between the pole and the side wall,
# alternately at y < -0.44 m, y > +0.44 m, y < -0.44 m: the vehicle must weave.
name: slalom_task
description: "Thesis V-B difficult task: slalom through three alternating thin poles."
duration_s: 30
seed: 0
start_enu_m: [-2.5, 0.0, 1.0]
goal: {kind: point, point_m: [2.5, 0.0, 1.0]}
obstacles:
  - {name: pole1, kind: static, size_m: [0.1, 0.1, 2.6], position_m: [-1.25, -0.15, 1.3]}
  - {name: pole2, kind: static, size_m: [0.1, 0.1, 2.6], position_m: [0.0, 0.15, 1.3]}
  - {name: pole3, kind: static, size_m: [0.1, 0.1, 2.6], position_m: [1.25, -0.15, 1.3]}
  - {name: wall1, kind: static, size_m: [0.1, 1.0, 2.6], position_m: [-1.25, 1.0, 1.3]}
  - {name: wall2, kind: static, size_m: [0.1, 1.0, 2.6], position_m: [0.0, -1.0, 1.3]}
  - {name: wall3, kind: static, size_m: [0.1, 1.0, 2.6], position_m: [1.25, 1.0, 1.3]}
planner: {horizon: 18}
end: {hold_at_goal_s: 1.0, land: false}
