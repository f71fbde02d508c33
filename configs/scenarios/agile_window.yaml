# Thesis VI-A (ii): three rapid passes each way through a narrow 0.7 x 0.7 m opening, tilt limit 20 deg.
# Ours (the thesis gives no frame): a frame of four 0.05 m thick members in the plane x = 0, placed so that
# their collision ellipsoids S_o (cuboid-bounding, beta_o = 0.2: 0.243 m beyond each member's centre line)
# leave a 0.7 x 0.7 m opening, y in [-0.35, 0.35], z in [1.0, 1.7]: the planner must shrink the 0.77 m
# cable's vertical extent below 0.7 m by swinging the load. Physically the opening is 1.14 x 1.14 m (a frame
# with a physical 0.7 m opening leaves the planner a 0.26 m gap between the ellipsoids, which no 0.77 m
# cable fits). Workspace ceiling 2.6 m. Passes as in agile_bar.yaml.
# beta_e of the frame: the planner's static_expanded_buffer_m (0.3 m, configs/planner/default.yaml). With
# beta_e = 1.0 (the thesis' value for people, VI-B; it gives none for VI-A) the members' S_e fill the room
# round the opening and their potential field (eq 29) is a basin the vehicle stops in 1.1 m before the frame
# (0 of 6 passes).
name: agile_window
description: "Thesis VI-A (ii): 3 passes each way through a 0.7 x 0.7 m opening (between the S_o), tilt 20 deg."
duration_s: 60
seed: 0
start_enu_m: [-2.0, 0.0, 1.6]
goal:
  kind: waypoints
  waypoints_m: [[1.5, 0, 1.6], [-1.5, 0, 1.6], [1.5, 0, 1.6], [-1.5, 0, 1.6], [1.5, 0, 1.6], [-1.5, 0, 1.6]]
  tolerance_m: 0.2
obstacles:
  - {name: post_left, kind: static, size_m: [0.05, 0.05, 2.6], position_m: [0.0, 0.5933, 1.3]}
  - {name: post_right, kind: static, size_m: [0.05, 0.05, 2.6], position_m: [0.0, -0.5933, 1.3]}
  - {name: sill, kind: static, size_m: [0.05, 1.24, 0.05], position_m: [0.0, 0.0, 0.7567]}
  - {name: lintel, kind: static, size_m: [0.05, 1.24, 0.05], position_m: [0.0, 0.0, 1.9433]}
planner: {horizon: 18, limits: {tilt_max_deg: 20.0, climb_rate_max_m_s: 1.0, swing_angle_max_deg: 60.0, swing_rate_max_rad_s: 8.0, speed_max_m_s: 4.0}}
end: {hold_at_goal_s: 120.0, land: false}   # never end early at the last waypoint (= near the start)
