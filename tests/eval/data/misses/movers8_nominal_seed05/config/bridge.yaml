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
    - -1.4425346956447265
    - -0.18044671875481066
    - 0.9
    velocity_m_s:
    - 0.17759745232021826
    - 0.5641178051424871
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
    - -1.354347152436314
    - -0.9887028800124387
    - 0.9
    velocity_m_s:
    - 0.4999522868625519
    - -0.0408421794931714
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
    - -0.20230582413265674
    - 0.08901290045324495
    - 0.9
    velocity_m_s:
    - 0.9800920279838014
    - -0.09195401892042969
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
    - -2.1110813613121975
    - 1.0865944173253568
    - 0.9
    velocity_m_s:
    - 0.6185784413613594
    - -0.6629199663108495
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
    - 0.9562582540297959
    - -0.24109822270987658
    - 0.9
    velocity_m_s:
    - 0.6451127127100553
    - -0.01165538763223624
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
    - 1.686482654221284
    - 0.2834084090162059
    - 0.9
    velocity_m_s:
    - -0.5659219659472439
    - -0.642644497451362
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
    - 1.9544613794624732
    - -0.5910279264729013
    - 0.9
    velocity_m_s:
    - 0.11950860128672806
    - 0.17308018061742006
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
    - 2.1077092688013472
    - -0.11900231531971284
    - 0.9
    velocity_m_s:
    - -0.4175057673540165
    - 0.32914199000759237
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
- tcp/127.0.0.1:37619
zenoh_listen:
- tcp/127.0.0.1:0
mocap_topic: sim
lockstep_period_s: 0.05
initial_swing_rad: null
world_starts_with_mission: true
params:
  GUID_TIMEOUT: 0.5
