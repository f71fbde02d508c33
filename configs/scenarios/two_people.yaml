# Thesis VI-B.2: two people walk at random for 150 s (mean 0.5 m/s, max 1.2 m/s: sim_bridge.world random_walk,
# 0.5 x 0.5 x 1.8 m cuboids) while the goal moves anticlockwise on an ellipse with semi-axes (1.6, 0.4) m at
# 1.4 m height, period 8 s of simulated time (the onboard process moves it, from its first NMPC cycle; until then
# it waits at its start). N = 18, default weights, no steering. The vehicle starts on the ellipse at (1.6, 0, 1.4);
# the walkers start at fixed points clear of it and move from the mission start; their walks are drawn from
# the run's seed.
name: two_people
description: "Thesis VI-B.2: two people walking at random for 150 s around an elliptical moving goal."
duration_s: 150
seed: 0
start_enu_m: [1.6, 0.0, 1.4]
goal: {kind: ellipse, center_m: [0.0, 0.0], semi_axes_m: [1.6, 0.4], height_m: 1.4, period_s: 8.0, direction: anticlockwise}
obstacles_start_with_mission: true
obstacles:
  - {name: person1, kind: random_walk, size_m: [0.5, 0.5, 1.8], position_m: [0.0, 1.1, 0.9], mean_speed_m_s: 0.5, max_speed_m_s: 1.2}
  - {name: person2, kind: random_walk, size_m: [0.5, 0.5, 1.8], position_m: [-1.5, -1.1, 0.9], mean_speed_m_s: 0.5, max_speed_m_s: 1.2}
end: {hold_at_goal_s: 2.0, land: false}
