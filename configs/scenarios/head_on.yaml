# Thesis V-A1 (article V-A1, Fig. 7): head-on position swap with one dynamic obstacle.
# The vehicle starts at (-2.0, 0, 1.1) with a random initial swing |theta_l|, |phi_l| < 10 deg (drawn per seed,
# applied when the planner takes over); one person (0.5 x 0.5 x 1.8 m cuboid: the thesis gives no size,
# SEED-NOTES) walks at 0.5 m/s straight at it, so they swap places. The person's clock starts with the
# mission (obstacles_start_with_mission). Deviation (ours): the person starts at (2.7, 0), not (2.0, 0),
# because a goal inside an obstacle's S_o (semi-axes 0.63 m here) is refused by the onboard side; at 2.7 m
# the goal (2.0, 0, 1.1) is just outside it. The meeting happens ~1.4 s later than in the thesis.
# Swept by configs/campaigns/head_on.yaml: planner.horizon 10..26 step 4, steering off/on (n_d = 8).
name: head_on
description: "Thesis V-A1: head-on swap with one person at 0.5 m/s, random initial swing < 10 deg."
duration_s: 20
seed: 0
start_enu_m: [-2.0, 0.0, 1.1]
goal: {kind: point, point_m: [2.0, 0.0, 1.1]}
initial_swing_max_deg: 10
obstacles_start_with_mission: true
obstacles:
  - name: person1
    kind: constant_velocity
    size_m: [0.5, 0.5, 1.8]
    position_m: [2.7, 0.0, 0.9]
    velocity_m_s: [-0.5, 0.0, 0.0]
    bounce: true
planner: {horizon: 18}
end: {hold_at_goal_s: 1.0, land: false}
