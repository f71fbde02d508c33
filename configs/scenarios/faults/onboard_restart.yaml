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
# Killed at 3.3 s, while the planner brakes into the goal. How far the payload goes while we are dead depends on
# the last setpoint, which the autopilot holds for GUID_TIMEOUT (0.5 s) before it drifts level under drag: the
# payload's largest x (the end wall at 3.0 m) was 1.97 m killed at 2.7 s, 3.58 m at 3.0 s, 2.40 m at 3.3 s, 2.82 m at
# 3.4 s, 3.58 m at 3.6 s (session 28; SAFETY.md, "onboard process dies"; `python -m tools.restart_at`). In lock-step
# `mavp sim` holds the simulator at the fault's time, so the kill lands on that period every run (before, it landed
# a period or two late on a loaded machine, and CI once saw the payload past the wall). This scenario shows the
# restart and the take-over; the workspace is not ours to keep while we are dead.
faults:
  - {kind: onboard_restart, at_s: 3.3, duration_s: 2.0}
# what SAFETY.md's row says the flight must show (mavp.sim.expect; `mavp faults` checks it)
expect: {events: [[resumed control of an airborne vehicle]]}
