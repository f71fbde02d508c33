# Ground station config (groundstation.config.GroundConfig), documented example.
# Run: mavp ground --config configs/ground/example.yaml   (or python -m groundstation --config ...)
# Every key is optional; unknown keys are refused with the legal ones listed.

vehicle: mavp1                      # wire namespace: mavp/mavp1/...

zenoh:                              # peer endpoints (loopback here; the onboard process listens)
  listen: []
  connect: [tcp/127.0.0.1:7447]

mocap:
  # sim | replay | vicon | optitrack | qualisys | vrpn | mock
  #   sim: the simulator's raw stream mavp/sim/<vehicle>/mocap/* (ENU already)
  #   replay: the /mocap/<body> records of an MCAP log (log_path, speed, loop)
  #   vicon/optitrack/qualisys/vrpn/mock: through the `motioncapture` package, in a watched child process
  kind: optitrack
  hostname: mocap-server.local      # mocap server host[:port] (your lab network)
  options: {}                       # extra motioncapture options (mock: rigid_bodies: "cf(0,0,1,1,0,0,0)")
  connect_timeout_s: 3.0            # watchdog: a connect still blocked after this is reported unhealthy
  frame_timeout_s: 0.5              # healthy while the last frame is younger than this [s]
  reconnect_s: 2.0                  # retry after a failed connection [s]

frame:                              # mocap frame -> ENU:  p_enu = R (scale p) + translation_m
  rotation: y_up                    # identity | y_up (Motive default: ENU = (x, -z, y)) | ned
  # matrix: [[1, 0, 0], [0, 0, -1], [0, 1, 0]]   # rows of R_enu_mocap; overrides rotation
  translation_m: [0.0, 0.0, 0.0]
  scale: 1.0                        # mocap length unit -> m (0.001 if the server sends mm)
  body_axes: world                  # world: rigid bodies defined parallel to the mocap axes; flu: already FLU

bodies:                             # mocap names -> wire names
  vehicle: bebop2                   # the vehicle's rigid body
  payload: payload                  # the payload marker/body (orientation dropped: a single marker)
  rename: {helmet_1: alice, helmet_2: bob}
  ignore: [calibration_wand]
  forward_unlisted: true            # bodies not listed below are republished and listed as people

obstacles:                          # published as ObstacleList on mavp/<vehicle>/people at 1 Hz
  - {name: alice, kind: person}                     # person default size 0.5 x 0.5 x 1.8 m
  - {name: bob, kind: person, size_m: [0.6, 0.6, 1.9]}
  - {name: pillar, kind: static, size_m: [0.4, 0.4, 2.6]}

goal:                               # goal program: none | point | waypoints | ellipse
  kind: ellipse                     # thesis VI-B.2 moving goal
  center_m: [0.0, 0.0]
  semi_axes_m: [1.6, 0.4]
  height_m: 1.4
  period_s: 8.0
  direction: anticlockwise          # seen from above
  rate_hz: 10.0                     # re-sent with the same goal_id
  # kind: waypoints
  # waypoints_m: [[-2.0, 0.0, 1.2], [2.0, 0.0, 1.2]]
  # tolerance_m: 0.2                # next waypoint once the vehicle is this close
  # loop: false
  # onboard: true                   # sent once as a route; the onboard process switches the legs itself
  #                                 # (false: this station sends each one when it sees the last reached)
  # kind: point
  # point_m: [1.0, 0.0, 1.2]

query_timeout_s: 2.0                # goal/cmd query timeout
people_rate_hz: 1.0
log_path: logs/ground-{time}.mcap   # MCAP flight log; {time} -> YYYYmmdd-HHMMSS; null for none
