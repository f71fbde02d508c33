# Fault injection (SAFETY.md): each planner step takes 80 ms more for 1 s: deadline misses counted and reported, the flight goes on
name: fault_planner_overrun
description: "each planner step takes 80 ms more for 1 s: deadline misses counted and reported, the flight goes on"
duration_s: 16
start_enu_m: [-1.5, 0.0, 1.0]
goal: {kind: point, point_m: [1.5, 0.0, 1.0]}
obstacles:
  - {name: person1, kind: static, position_m: [0.0, 0.9, 0.9], size_m: [0.5, 0.5, 1.8]}
end: {hold_at_goal_s: 3.0, land: true}
failsafe: {}
faults:
  - {kind: planner_overrun, at_s: 3.0, duration_s: 1.0, extra_ms: 80}
# what SAFETY.md's row says the flight must show (mavp.sim.expect; `mavp faults` checks it)
expect: {reached_goal: true, events: [[deadline missed]], deadline_misses_at_least: 10}
