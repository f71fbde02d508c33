# /etc/mavp/onboard.yaml on the companion computer (onboard.config.OnboardConfig; every key optional,
# unknown keys are refused). Mode 640, owner root:mavp: it holds the MAVLink signing key.
vehicle: bebop2                          # configs/vehicles/<name>.yaml, or a path: your vehicle's file
namespace: mavp1                         # mavp/<namespace>/...; the ground's `vehicle:` must match
link: udpin://127.0.0.1:14551            # from mavlink-router (deploy/mavlink-router/main.conf)
# link: serial:///dev/ttyAMA0:921600     # or the UART itself, without mavlink-router
zenoh_listen: []
zenoh_connect: [tcp/127.0.0.1:7447]      # the local zenohd (deploy/zenoh/companion-router.json5)
rate_hz: 20
planner: default
planner_budget_fraction: 0.7             # each solve gets 0.7 of the period (35 ms at 20 Hz): the scout tries
                                         # the starts that fit and the rest in the next periods; null: none
mocap_keep_latest: 128                   # mocap poses wait in a ring of the newest 128; a process that falls
                                         # behind takes the newest of each body and stays current (null: every
                                         # pose, in order, however late)
estimator: kinematic
guided_mode: GUIDED_NOGPS                # or GUIDED (needs the EKF origin set, docs/deploy.md)
forward_mocap_hz: 40                     # VISION_POSITION_ESTIMATE to the EKF (VISO_TYPE 1)
goal_tolerance_m: 0.2
actuation_lag_s: 0.0                     # measure it (setpoint sent -> attitude moves, from a flight log of
                                         # `mavp excite`) and set it: the planner then plans from the state
                                         # predicted over it; 0: no compensation
use_disturbance_estimate: true           # wind / a wrong payload mass estimated and planned against
link_signing_key_hex: <64-hex-digit-key> # deploy/mavlink-signing-key.sh; the same key as the autopilot's
log: /var/log/mavp/onboard.mcap
