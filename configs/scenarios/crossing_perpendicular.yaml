# Thesis VI-B.1: fly (-1.5, 0, 1.9) -> (1.5, 0, 1.9) while a person walks across the path.
# The person (0.5 x 0.5 x 1.8 m cuboid; the thesis gives no size) walks from y = +1.3 to y = -1.3 at x = 0
# at 0.8 m/s, timed so that it crosses the straight path while the vehicle gets there.
name: crossing_perpendicular
description: "Thesis VI-B.1: a person walks perpendicular across the path (reported min separation 0.45 m)."
duration_s: 20
seed: 0
start_enu_m: [-1.5, 0.0, 1.9]
goal: {kind: point, point_m: [1.5, 0.0, 1.9]}
obstacles:
  - name: person1
    kind: path
    size_m: [0.5, 0.5, 1.8]
    waypoints_m: [[0.0, 1.3, 0.9], [0.0, -1.3, 0.9]]
    speed_m_s: 0.8
    start_s: 0.8
end: {hold_at_goal_s: 2.0, land: true}
