# Ground station for `mavp sim`: the simulator's raw mocap stream, already ENU with the wire's names.
vehicle: mavp1
zenoh: {connect: [tcp/127.0.0.1:7447]}
mocap: {kind: sim, frame_timeout_s: 0.5}
goal: {kind: none}
log_path: logs/ground-{time}.mcap
