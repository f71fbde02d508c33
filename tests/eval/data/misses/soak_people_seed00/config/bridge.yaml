vehicle: bebop2
vehicle_name: mavp1
start_pos_enu_m:
- 0.0
- 0.0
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
  - name: person1
    kind: random_walk
    size_m:
    - 0.5
    - 0.5
    - 1.8
    position_m:
    - -2.4
    - -0.9
    - 0.9
    velocity_m_s:
    - 0.0
    - 0.0
    - 0.0
    bounce: false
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
    keep_away_m: 1.0
  - name: person2
    kind: random_walk
    size_m:
    - 0.5
    - 0.5
    - 1.8
    position_m:
    - 2.4
    - -0.9
    - 0.9
    velocity_m_s:
    - 0.0
    - 0.0
    - 0.0
    bounce: false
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
    keep_away_m: 1.0
  - name: person3
    kind: random_walk
    size_m:
    - 0.5
    - 0.5
    - 1.8
    position_m:
    - -2.4
    - 0.9
    - 0.9
    velocity_m_s:
    - 0.0
    - 0.0
    - 0.0
    bounce: false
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
    keep_away_m: 1.0
  - name: person4
    kind: random_walk
    size_m:
    - 0.5
    - 0.5
    - 1.8
    position_m:
    - 2.4
    - 0.9
    - 0.9
    velocity_m_s:
    - 0.0
    - 0.0
    - 0.0
    bounce: false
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
    keep_away_m: 1.0
zenoh_connect:
- tcp/127.0.0.1:34415
zenoh_listen:
- tcp/127.0.0.1:0
mocap_topic: sim
lockstep_period_s: 0.05
initial_swing_rad: null
world_starts_with_mission: true
params:
  GUID_TIMEOUT: 0.5
