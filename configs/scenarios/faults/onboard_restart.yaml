# Fault injection (SAFETY.md): the onboard process is killed and restarted 2 s later: the autopilot levels after GUID_TIMEOUT, the new process takes over and holds position
name: fault_onboard_restart
description: "the onboard process is killed and restarted 2 s later: the autopilot levels after GUID_TIMEOUT, the new process takes over and holds position"
duration_s: 16
start_enu_m: [-1.5, 0.0, 1.0]
goal: {kind: point, point_m: [1.5, 0.0, 1.0]}
obstacles:
  - {name: person1, kind: static, position_m: [0.0, 0.9, 0.9], size_m: [0.5, 0.5, 1.8]}
end: {hold_at_goal_s: 3.0, land: true}
failsafe: {}
faults:
  - {kind: onboard_restart, at_s: 3.0, duration_s: 2.0}
# what SAFETY.md's row says the flight must show (mavp.sim.expect; `mavp faults` checks it)
expect: {events: [[resumed control of an airborne vehicle]]}
