# Thesis VI-B.1 (diagonal): fly (-1.5, 0, 1.9) -> (1.5, 0, 1.9) while a person (0.5 x 0.5 x 1.8 m cuboid;
# the thesis gives no size) walks diagonally across the path at 0.8 m/s, from (1.2, 1.2) to (-1.2, -1.2),
# crossing the straight path at x = 0 at the time the vehicle gets there (as in crossing_perpendicular.yaml).
name: crossing_diagonal
description: "Thesis VI-B.1: a person walks diagonally across the path (reported min separation 0.61 m)."
duration_s: 20
seed: 0
start_enu_m: [-1.5, 0.0, 1.9]
goal: {kind: point, point_m: [1.5, 0.0, 1.9]}
obstacles:
  - name: person1
    kind: path
    size_m: [0.5, 0.5, 1.8]
    waypoints_m: [[1.2, 1.2, 0.9], [-1.2, -1.2, 0.9]]
    speed_m_s: 0.8
    start_s: 0.8
end: {hold_at_goal_s: 2.0, land: true}
