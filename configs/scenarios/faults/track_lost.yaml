# Fault injection (SAFETY.md): the person's track is lost for 0.5 s: the track coasts at constant velocity, no collision
name: fault_track_lost
description: "the person's track is lost for 0.5 s: the track coasts at constant velocity, no collision"
duration_s: 16
start_enu_m: [-1.5, 0.0, 1.0]
goal: {kind: point, point_m: [1.5, 0.0, 1.0]}
obstacles:
  - {name: person1, kind: static, position_m: [0.0, 0.9, 0.9], size_m: [0.5, 0.5, 1.8]}
end: {hold_at_goal_s: 3.0, land: true}
failsafe: {}
faults:
  - {kind: track_lost, at_s: 2.5, duration_s: 0.5, body: person1}
# what SAFETY.md's row says the flight must show (mavp.sim.expect; `mavp faults` checks it)
expect: {reached_goal: true}
