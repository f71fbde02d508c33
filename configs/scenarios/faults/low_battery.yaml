# Fault injection (SAFETY.md): the autopilot reports 10 % battery: LAND
name: fault_low_battery
description: "the autopilot reports 10 % battery: LAND"
duration_s: 16
start_enu_m: [-1.5, 0.0, 1.0]
goal: {kind: point, point_m: [1.5, 0.0, 1.0]}
obstacles:
  - {name: person1, kind: static, position_m: [0.0, 0.9, 0.9], size_m: [0.5, 0.5, 1.8]}
end: {hold_at_goal_s: 3.0, land: true}
failsafe: {}
faults:
  - {kind: low_battery, at_s: 3.0}
# what SAFETY.md's row says the flight must show (mavp.sim.expect; `mavp faults` checks it)
expect: {ends: landed, events: [[->land, battery low]]}
