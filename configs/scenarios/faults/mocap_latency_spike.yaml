# Fault injection (SAFETY.md): mocap frames 0.3 s late for 1.5 s: HOLD while late, then the flight resumes
name: fault_mocap_latency_spike
description: "mocap frames 0.3 s late for 1.5 s: HOLD while late, then the flight resumes"
duration_s: 16
start_enu_m: [-1.5, 0.0, 1.0]
goal: {kind: point, point_m: [1.5, 0.0, 1.0]}
obstacles:
  - {name: person1, kind: static, position_m: [0.0, 0.9, 0.9], size_m: [0.5, 0.5, 1.8]}
end: {hold_at_goal_s: 3.0, land: true}
failsafe: {}
faults:
  - {kind: mocap_latency_spike, at_s: 3.0, duration_s: 1.5, extra_latency_s: 0.3}
# what SAFETY.md's row says the flight must show (mavp.sim.expect; `mavp faults` checks it)
expect: {reached_goal: true, events: [[->hold, mocap stale], [recovered]], in_order: true}
