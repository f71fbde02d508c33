# Thesis VI-A (i): three rapid passes each way over a high bar at 0.95 m under a virtual ceiling at 1.8 m
# (the system is 0.9 m tall at rest; it must swing the load to pass). N = 18, default weights, no steering.
# Ours (the thesis gives no bar size): a 0.04 x 3.0 x 0.04 m bar, top at 0.95 m, across the whole width at
# x = 0. Note its collision ellipsoid S_o (cuboid-bounding, beta_o = 0.2) reaches 1.17 m, so the planner's
# free gap under the 1.8 m ceiling is 0.63 m (< 0.77 m cable): harder than the physical 0.85 m gap. The pass
# needs the planner's swing-up (planner `swing_up`, on by default): at N = 18 (0.9 s) a plan from a hover does not
# find the swing and stops in front of the bar (the thesis' "deadlock"); `swing_up: {enabled: false}` flies that.
# Passes: waypoints +-1.5 m, the next sent when within 0.2 m (rapid, successive, bidirectional); start at
# (-2.0, 0, 1.5) so the last waypoint (-1.5, 0, 1.5) is distinct from the start.
name: agile_bar
description: "Thesis VI-A (i): 3 passes each way over a 0.95 m bar under a 1.8 m ceiling."
duration_s: 60
seed: 0
workspace: {min_m: [-3.0, -1.5, 0.0], max_m: [3.0, 1.5, 1.8]}
start_enu_m: [-2.0, 0.0, 1.5]
goal:
  kind: waypoints
  waypoints_m: [[1.5, 0, 1.5], [-1.5, 0, 1.5], [1.5, 0, 1.5], [-1.5, 0, 1.5], [1.5, 0, 1.5], [-1.5, 0, 1.5]]
  tolerance_m: 0.2
obstacles:
  - {name: bar, kind: static, size_m: [0.04, 3.0, 0.04], position_m: [0.0, 0.0, 0.93]}
planner: {horizon: 18}
end: {hold_at_goal_s: 120.0, land: false}   # never end early at the last waypoint (= near the start)
