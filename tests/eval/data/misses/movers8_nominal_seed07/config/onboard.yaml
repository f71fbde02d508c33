vehicle: bebop2
namespace: mavp1
link: udpin://127.0.0.1:37938
zenoh_connect:
- tcp/127.0.0.1:47157
zenoh_listen:
- tcp/127.0.0.1:0
rate_hz: 20.0
planner_overrides:
  horizon: 18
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
  takeoff_altitude_m: 1.0
log: /tmp/m8s7/runs/n_o=8/nominal/seed07/onboard.mcap
lockstep: true
