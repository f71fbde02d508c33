# Fault injection (SAFETY.md): mocap lost for good: HOLD after 0.2 s, LAND after 1.0 s, the autopilot lands
name: fault_mocap_dropout_permanent
description: "mocap lost for good: HOLD after 0.2 s, LAND after 1.0 s, the autopilot lands"
duration_s: 16
start_enu_m: [-1.5, 0.0, 1.0]
goal: {kind: point, point_m: [1.5, 0.0, 1.0]}
obstacles:
  - {name: person1, kind: static, position_m: [0.0, 0.9, 0.9], size_m: [0.5, 0.5, 1.8]}
end: {hold_at_goal_s: 3.0, land: true}
failsafe: {}
faults:
  - {kind: mocap_dropout, at_s: 3.0}
# what SAFETY.md's row says the flight must show (mavp.sim.expect; `mavp faults` checks it)
expect: {ends: landed, events: [[->hold, mocap stale], [->land, mocap stale]], in_order: true}
