# The estimator matched to the bench's truth (mavp bench estimator's default config, compared with thesis.yaml,
# Table 11-2; issue 4's targets). The flown one is kinematic.yaml (onboard `estimator`'s default since session 19):
# this file with the positions' process noise 100x smaller, since a flown position integrates its velocity.
# Variances per 0.05 s step (dt_ref_s), scaled linearly with the actual mocap dt.
#
# Why these numbers: measured, not guessed. The measurement noise R follows the mocap's marker noise
# (sigma 3e-3 m on each marker, the thesis' Section 11-3 figure): positions 9e-6 m^2; a swing angle sees
# two markers over the cable length, (2 * 9e-6) / 0.77^2 = 3.0e-5 rad^2; attitude sigma 3e-3 rad.
# The process noise Q is the thesis evaluation's own truth noise (sigma 0.01 per 0.05 s step, on every
# state), i.e. the filter is matched to the disturbance it is scored against. Table 11-2's Q (0.1 m^2 per
# step on positions, 10 (m/s)^2 on velocities) trusts the model ~1000x less than that and gives up
# 5-15 NRMSE points on the rates (bench). On hardware re-tune q_rate_diag from flight logs (NIS, below).
# The climb states join the UKF (vertical_channel: ukf): they are unmeasured in the LKF but observable
# through z_q, which lifts the zdot fit from ~70 % to ~82 % in the bench (prediction-only: thesis.yaml).
name: tuned-matched
vertical_channel: ukf
lkf:
  q_attitude_diag: [1.0e-4, 1.0e-4, 1.0e-4, 1.0e-4]
  q_climb_diag: [1.0e-4, 1.0e-4]
  r_attitude_diag: [9.0e-6, 9.0e-6]
ukf:
  q_config_diag: [1.0e-4, 1.0e-4, 1.0e-4, 1.0e-4, 1.0e-4]
  q_rate_diag: [1.0e-4, 1.0e-4, 1.0e-4, 1.0e-4, 1.0e-4]
  r_config_diag: [9.0e-6, 9.0e-6, 9.0e-6, 3.0e-5, 3.0e-5]   # used when marker_std_m is null
  marker_std_m: 3.0e-3   # R of q built per frame from the marker noise: correlated, right at large swing
  alpha: 0.1
  beta: 2.0
  kappa: 0.0
  # Offset-free estimation: an external force on the quadrotor f_q (ENU, N) joins the UKF as a random
  # walk and enters the model as w = [f_q, 0, 0, 0], so a persistent force (wind: 0.3 m/s on k_Dq = 0.28
  # is ~0.1 N) is estimated instead of biasing the velocity (off: +0.2..0.3 m/s for as long as it blows).
  # q is a trade-off, measured (bench, 10 seeds, noise "all"): the bench's truth has no persistent force,
  # only white kicks, and the force state low-passes them into the velocity. q = 1e-5 N^2 per step costs
  # vx/vy ~1/0.4 NRMSE points (95.3/95.2 against the 95 target) and removes a 0.1 N step's velocity bias
  # with a ~2 s time constant at 120 Hz mocap (0.08 m/s left after 1 s, 0.02 after 3.5 s; off: 0.2 m/s
  # for good); q = 1e-4 halves that time but gives vx/vy 94.0/94.3, q = 1e-3 (~1 s) 92.4/93.0.
  # p0 = 4e-4 (0.02 N std) is about the steady-state variance: larger lets the force soak up the start-up
  # transient of a wrong initial state (bench: -0.7 points on vx at 1e-2).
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
# The cable length, measured online (onboard.estimation.cable): the mean suspension-to-payload distance
# over frames with the payload off the floor and within 15 % of the configured length. It replaces the
# configured (tape-measured) length in the UKF's model and the planner after 60 samples (0.5 s at 120 Hz).
# A 5 % error otherwise misplaces the planned payload by up to 4 cm at a 45 deg swing.
cable:
  enabled: true
  time_constant_s: 2.0
  min_samples: 60
  max_relative_error: 0.15
  min_payload_height_m: 0.10
