vehicle: bebop2
vehicle_name: mavp1
start_pos_enu_m:
- -2.5
- -1.0
- 0.0
fidelity:
  max_substep_s: 0.005
  actuation_lag_s: 0.0
  payload_mass_scale: 1.0
  cable_length_scale: 1.0
  drag_scale: 1.0
  wind_mean_enu_m_s:
  - 0.0
  - 0.0
  - 0.0
  wind_gust_std_m_s: 0.0
  wind_gust_tau_s: 2.0
  climb_loop_rejection_tau_s: 0.5
  rotor_wash_force_n: 0.0
  slack_cable: false
  cable_stiffness_n_m: 500.0
  cable_damping_n_s_m: 0.5
  mocap:
    rate_hz: 120.0
    position_noise_std_m: 0.0
    orientation_noise_std_rad: 0.0
    latency_s: 0.0
    dropout_probability: 0.0
    body_dropout_probability: 0.0
    outages_s: []
    track_obstacles: true
    latency_spikes_s: []
    body_outages: []
    nan_frames_s: []
world:
  workspace:
    min_m:
    - -3.0
    - -1.5
    - 0.0
    max_m:
    - 3.0
    - 1.5
    - 2.6
  obstacles:
  - name: mover0
    kind: constant_velocity
    size_m:
    - 0.5
    - 0.5
    - 1.8
    position_m:
    - -1.2211634479353046
    - -0.13711719008112744
    - 0.9
    velocity_m_s:
    - 0.3824216841359737
    - 0.8518339425912307
    - 0.0
    bounce: true
    start_s: 0.0
    waypoints_m: []
    speed_m_s: 0.5
    loop: false
    mean_speed_m_s: 0.5
    max_speed_m_s: 1.2
    min_speed_m_s: 0.1
    speed_std_m_s: 0.3
    speed_hold_s: 2.0
    relax_s: 0.5
    turn_rate_deg_s: 120.0
    keep_away_m: 0.0
  - name: mover1
    kind: constant_velocity
    size_m:
    - 0.5
    - 0.5
    - 1.8
    position_m:
    - -1.376222852171369
    - -0.5515652986939695
    - 0.9
    velocity_m_s:
    - 0.1111193942000792
    - -0.07997091913310103
    - 0.0
    bounce: true
    start_s: 0.0
    waypoints_m: []
    speed_m_s: 0.5
    loop: false
    mean_speed_m_s: 0.5
    max_speed_m_s: 1.2
    min_speed_m_s: 0.1
    speed_std_m_s: 0.3
    speed_hold_s: 2.0
    relax_s: 0.5
    turn_rate_deg_s: 120.0
    keep_away_m: 0.0
  - name: mover2
    kind: constant_velocity
    size_m:
    - 0.5
    - 0.5
    - 1.8
    position_m:
    - -2.436362312621945
    - 0.696115905439155
    - 0.9
    velocity_m_s:
    - -0.018073735184411563
    - -0.03930682140659933
    - 0.0
    bounce: true
    start_s: 0.0
    waypoints_m: []
    speed_m_s: 0.5
    loop: false
    mean_speed_m_s: 0.5
    max_speed_m_s: 1.2
    min_speed_m_s: 0.1
    speed_std_m_s: 0.3
    speed_hold_s: 2.0
    relax_s: 0.5
    turn_rate_deg_s: 120.0
    keep_away_m: 0.0
  - name: mover3
    kind: constant_velocity
    size_m:
    - 0.5
    - 0.5
    - 1.8
    position_m:
    - 0.1574100305870565
    - 1.0369000753646933
    - 0.9
    velocity_m_s:
    - 0.0008851572217941353
    - 0.013527213973300818
    - 0.0
    bounce: true
    start_s: 0.0
    waypoints_m: []
    speed_m_s: 0.5
    loop: false
    mean_speed_m_s: 0.5
    max_speed_m_s: 1.2
    min_speed_m_s: 0.1
    speed_std_m_s: 0.3
    speed_hold_s: 2.0
    relax_s: 0.5
    turn_rate_deg_s: 120.0
    keep_away_m: 0.0
  - name: mover4
    kind: constant_velocity
    size_m:
    - 0.5
    - 0.5
    - 1.8
    position_m:
    - 1.0799689726131634
    - 0.9187923050243567
    - 0.9
    velocity_m_s:
    - -0.2854129086051668
    - -0.09597072527417405
    - 0.0
    bounce: true
    start_s: 0.0
    waypoints_m: []
    speed_m_s: 0.5
    loop: false
    mean_speed_m_s: 0.5
    max_speed_m_s: 1.2
    min_speed_m_s: 0.1
    speed_std_m_s: 0.3
    speed_hold_s: 2.0
    relax_s: 0.5
    turn_rate_deg_s: 120.0
    keep_away_m: 0.0
  - name: mover5
    kind: constant_velocity
    size_m:
    - 0.5
    - 0.5
    - 1.8
    position_m:
    - 0.6720321632795208
    - 0.3232245017546176
    - 0.9
    velocity_m_s:
    - -0.3348975803041486
    - -0.15557175946382445
    - 0.0
    bounce: true
    start_s: 0.0
    waypoints_m: []
    speed_m_s: 0.5
    loop: false
    mean_speed_m_s: 0.5
    max_speed_m_s: 1.2
    min_speed_m_s: 0.1
    speed_std_m_s: 0.3
    speed_hold_s: 2.0
    relax_s: 0.5
    turn_rate_deg_s: 120.0
    keep_away_m: 0.0
  - name: mover6
    kind: constant_velocity
    size_m:
    - 0.5
    - 0.5
    - 1.8
    position_m:
    - -0.6906745953451616
    - -0.674891369876425
    - 0.9
    velocity_m_s:
    - -0.2700432690904812
    - -0.16706483114529155
    - 0.0
    bounce: true
    start_s: 0.0
    waypoints_m: []
    speed_m_s: 0.5
    loop: false
    mean_speed_m_s: 0.5
    max_speed_m_s: 1.2
    min_speed_m_s: 0.1
    speed_std_m_s: 0.3
    speed_hold_s: 2.0
    relax_s: 0.5
    turn_rate_deg_s: 120.0
    keep_away_m: 0.0
  - name: mover7
    kind: constant_velocity
    size_m:
    - 0.5
    - 0.5
    - 1.8
    position_m:
    - 1.2885290402319693
    - -0.8706847315807273
    - 0.9
    velocity_m_s:
    - 0.18178652440126453
    - -0.8972766989452652
    - 0.0
    bounce: true
    start_s: 0.0
    waypoints_m: []
    speed_m_s: 0.5
    loop: false
    mean_speed_m_s: 0.5
    max_speed_m_s: 1.2
    min_speed_m_s: 0.1
    speed_std_m_s: 0.3
    speed_hold_s: 2.0
    relax_s: 0.5
    turn_rate_deg_s: 120.0
    keep_away_m: 0.0
zenoh_connect:
- tcp/127.0.0.1:47157
zenoh_listen:
- tcp/127.0.0.1:0
mocap_topic: sim
lockstep_period_s: 0.05
initial_swing_rad: null
world_starts_with_mission: true
params:
  GUID_TIMEOUT: 0.5
