# Thesis V-A2 (article V-A2, Fig. 9): (-2.5, -1, 1) -> (2.5, 1, 1) among n_o randomly placed obstacles with
# random velocities <= 1 m/s, N = 18, no steering. The generator (the thesis gives none) is
# mavp.sim.scenario.RandomObstacles: people-sized cuboids 0.5 x 0.5 x 1.8 m, centres uniform over the floor
# where they fit and >= 1 m (horizontally) from start and goal, speed U[0, 1] m/s, heading U[-pi, pi),
# constant velocity reflected at the walls; drawn per seed. Obstacles start moving with the mission.
# The campaign (configs/campaigns/many_movers.yaml) sweeps random_obstacles.count over 2, 4, 6, 8.
name: many_movers
description: "Thesis V-A2: n_o random dynamic obstacles (<= 1 m/s), N = 18, no steering."
duration_s: 25
seed: 0
start_enu_m: [-2.5, -1.0, 1.0]
goal: {kind: point, point_m: [2.5, 1.0, 1.0]}
obstacles_start_with_mission: true
random_obstacles: {count: 8, max_speed_m_s: 1.0, min_distance_m: 1.0}
planner: {horizon: 18}
end: {hold_at_goal_s: 1.0, land: false}
