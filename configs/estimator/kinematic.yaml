# The flown estimator (onboard `estimator`'s default since session 19; ours, session 17): default.yaml, the filter
# matched to the bench's truth, with the positions' process noise 100x smaller. A position is the integral of its
# velocity; default.yaml's 1e-4 m^2 per 0.05 s step (sigma 1 cm, the bench's truth noise on every state) lets the
# filter move its position with the measurements while its velocity lags. On the mismatched plant (table4, wind 0.3
# m/s + gusts, mass/cable errors, 50 ms lag) that left the velocity biased against the wind: simple task, seed 0,
# mean error +0.163 m/s in x over the flight (rms 0.165); with 1e-6 (sigma 1 mm per step) +0.018 (rms 0.025). README
# "Beyond the thesis". Otherwise default.yaml (its comments say why each number is what it is).
name: kinematic
vertical_channel: ukf
lkf:
  q_attitude_diag: [1.0e-4, 1.0e-4, 1.0e-4, 1.0e-4]
  q_climb_diag: [1.0e-4, 1.0e-4]
  r_attitude_diag: [9.0e-6, 9.0e-6]
ukf:
  q_config_diag: [1.0e-6, 1.0e-6, 1.0e-6, 1.0e-4, 1.0e-4]   # positions 1e-6 (default.yaml: 1e-4), angles as there
  q_rate_diag: [1.0e-4, 1.0e-4, 1.0e-4, 1.0e-4, 1.0e-4]
  r_config_diag: [9.0e-6, 9.0e-6, 9.0e-6, 3.0e-5, 3.0e-5]   # used when marker_std_m is null
  marker_std_m: 3.0e-3   # R of q built per frame from the marker noise: correlated, right at large swing
  alpha: 0.1
  beta: 2.0
  kappa: 0.0
  disturbance:
    enabled: true
    q_force_diag: [1.0e-5, 1.0e-5, 1.0e-5]   # random-walk variance of [fx, fy, fz] per dt_ref, N^2
    p0_force_diag: [4.0e-4, 4.0e-4, 4.0e-4]  # initial (and re-initialisation) variance, N^2; mean 0
    max_abs_n: 1.0                            # the estimate is clipped to +-1 N per axis (~0.2 g)
dt_ref_s: 0.05
max_step_s: 0.05
gate_probability: 0.9999          # NIS gate: chi-square quantile (5 dof: 25.7)
max_consecutive_rejections: 12    # 0.1 s at 120 Hz, then re-initialise from the measurement
healthy_max_age_s: 0.25
healthy_max_pos_std_m: 0.10
cable:
  enabled: true
  time_constant_s: 2.0
  min_samples: 60
  max_relative_error: 0.15
  min_payload_height_m: 0.10
