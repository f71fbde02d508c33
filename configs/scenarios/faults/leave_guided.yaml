# Fault injection (SAFETY.md): a pilot switches the autopilot to LOITER: the setpoint stream stops at once, the autopilot holds
name: fault_leave_guided
description: "a pilot switches the autopilot to LOITER: the setpoint stream stops at once, the autopilot holds"
duration_s: 16
start_enu_m: [-1.5, 0.0, 1.0]
goal: {kind: point, point_m: [1.5, 0.0, 1.0]}
obstacles:
  - {name: person1, kind: static, position_m: [0.0, 0.9, 0.9], size_m: [0.5, 0.5, 1.8]}
end: {hold_at_goal_s: 3.0, land: true}
failsafe: {}
faults:
  - {kind: leave_guided, at_s: 3.0}
# what SAFETY.md's row says the flight must show (mavp.sim.expect; `mavp faults` checks it)
expect: {events: [[->pilot, LOITER]]}
