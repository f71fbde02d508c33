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
# Killed at 3.3 s, while the planner brakes into the goal. Killed while it still commands full tilt towards the
# end wall, the autopilot holds that last setpoint for GUID_TIMEOUT (0.5 s) and then drifts level under drag: at
# 2.7 s the payload went 1.4 m past the wall; at 3.0 s, where the plan turns from accelerating to braking, 9 cm
# past it or 0.8 m inside, by which was the last setpoint (SAFETY.md, "onboard process dies";
# `python -m tools.restart_at`). This scenario shows the restart and the take-over; the workspace is not ours to
# keep while we are dead.
faults:
  - {kind: onboard_restart, at_s: 3.3, duration_s: 2.0}
# what SAFETY.md's row says the flight must show (mavp.sim.expect; `mavp faults` checks it)
expect: {events: [[resumed control of an airborne vehicle]]}
