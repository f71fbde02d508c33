# Fault injection (SAFETY.md): every planner step raises for 0.5 s: the onboard process flies on; HOLD after 5 failures in a row, LAND after 2 s more (the planner failing rule)
name: fault_planner_error
description: "every planner step raises for 0.5 s: the process flies on, HOLD after 5 failures in a row, then LAND"
duration_s: 16
start_enu_m: [-1.5, 0.0, 1.0]
goal: {kind: point, point_m: [1.5, 0.0, 1.0]}
obstacles:
  - {name: person1, kind: static, position_m: [0.0, 0.9, 0.9], size_m: [0.5, 0.5, 1.8]}
end: {hold_at_goal_s: 3.0, land: true}
failsafe: {}
faults:
  - {kind: planner_error, at_s: 3.0, duration_s: 0.5}
# what SAFETY.md's row says the flight must show (mavp.sim.expect; `mavp faults` checks it)
expect:
  ends: landed
  reached_goal: false
  in_order: true
  events: [[planner raised, 1 in a row], ["->hold", planner failed 5x], ["->land", planner still failing]]
