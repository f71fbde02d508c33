# Fault injection (SAFETY.md): a push (a gust, a hand) carries the vehicle more than 0.3 m outside the
# workspace: RETURN to the nearest point 0.3 m inside, then the goal again
name: fault_geofence_push
description: "a 0.8 s push of 1.5 N across the room carries the vehicle out of the geofence: RETURN, then on to the goal"
duration_s: 20
start_enu_m: [-1.5, 1.0, 1.2]
goal: {kind: point, point_m: [1.5, 1.0, 1.2]}
end: {hold_at_goal_s: 2.0, land: true}
failsafe: {}
faults:
  - {kind: push, at_s: 3.0, duration_s: 0.8, force_n: [0.0, 1.5, 0.0]}
# what SAFETY.md's row says the flight must show (mavp.sim.expect; `mavp faults` checks it)
expect: {reached_goal: true, workspace_breach: true,   # the push carries it out: that breach is the fault
         events: [[->return, geofence breached], [return->hover, back inside the geofence]], in_order: true,
         no_events: [[->land, geofence], [->land, not back inside]]}
