vehicle: bebop2
namespace: mavp1
link: udpin://127.0.0.1:53265
zenoh_connect:
- tcp/127.0.0.1:34415
zenoh_listen:
- tcp/127.0.0.1:0
rate_hz: 20.0
planner_overrides:
  obstacles:
    person_buffer_m: 0.35
  refuge:
    enabled: true
  scout:
    enabled: false
  workspace:
    min_enu_m:
    - -3.0
    - -1.5
    - 0.0
    max_enu_m:
    - 3.0
    - 1.5
    - 2.6
  dt_s: 0.05
failsafe:
  takeoff_altitude_m: 1.4
log: /tmp/s31/soak_noscout0/onboard.mcap
lockstep: true
