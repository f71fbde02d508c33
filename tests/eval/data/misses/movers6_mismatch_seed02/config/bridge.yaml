vehicle: bebop2
vehicle_name: mavp1
start_pos_enu_m:
- -2.5
- -1.0
- 0.0
fidelity:
  max_substep_s: 0.005
  actuation_lag_s: 0.05
  payload_mass_scale: 1.2
  cable_length_scale: 0.95
  drag_scale: 1.0
  wind_mean_enu_m_s:
  - 0.23420639906932778
  - -0.18747629886195957
  - 0.0
  wind_gust_std_m_s: 0.2
  wind_gust_tau_s: 2.0
  climb_loop_rejection_tau_s: 0.5
  rotor_wash_force_n: 0.0
  slack_cable: false
  cable_stiffness_n_m: 500.0
  cable_damping_n_s_m: 0.5
  mocap:
    rate_hz: 120.0
    position_noise_std_m: 0.003
    orientation_noise_std_rad: 0.003
    latency_s: 0.005
    dropout_probability: 0.02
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
    - -0.6573160663847726
    - 0.3058010656784538
    - 0.9
    velocity_m_s:
    - 0.5941697879910928
    - 0.341674033050208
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
    - -1.2600281072625008
    - 0.08751284329812359
    - 0.9
    velocity_m_s:
    - 0.41703295011471847
    - -0.4169767430346303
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
    - 2.4384123133782625
    - -0.6537256872568031
    - 0.9
    velocity_m_s:
    - -0.3547961877890359
    - 0.046292301165320245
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
    - 0.724905092116499
    - 0.5784859029596205
    - 0.9
    velocity_m_s:
    - -0.09741157799497283
    - 0.02637702433900134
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
    - -0.38783682916599904
    - -0.15474364657697182
    - 0.9
    velocity_m_s:
    - -0.21267370906179373
    - 0.6621625800926008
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
    - -0.09453057495893358
    - -0.9382915857574723
    - 0.9
    velocity_m_s:
    - 0.216400670868726
    - -0.38168858058619093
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
- tcp/127.0.0.1:54037
zenoh_listen:
- tcp/127.0.0.1:0
mocap_topic: sim
lockstep_period_s: 0.05
initial_swing_rad: null
world_starts_with_mission: true
params:
  GUID_TIMEOUT: 0.5
