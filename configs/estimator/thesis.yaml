# The thesis' cascaded estimator tuning, Table 11-2 (report Section 11-2-2), on this project's cascade.
# Variances per 0.05 s step (dt_ref_s), scaled with the actual dt. Equal to the schema's defaults.
name: thesis-table-11-2
vertical_channel: predict        # x_z only predicted in the LKF (Section 11-1-3)
lkf:
  q_attitude_diag: [0.01, 0.01, 0.01, 0.01]   # Q_LKF, theta_q and phi_q states
  q_climb_diag: [0.0, 0.0]                    # Q_LKF, zdot_u states (prediction only)
  r_attitude_diag: [0.01, 0.01]               # R_LKF, rad^2
ukf:
  q_config_diag: [0.1, 0.1, 1.0, 0.1, 0.1]    # Q_UKF, q
  q_rate_diag: [10.0, 10.0, 1.0, 0.1, 0.1]    # Q_UKF, q_dot
  r_config_diag: [1.0e-4, 1.0e-4, 1.0e-4, 1.0e-4, 1.0e-4]   # R_UKF
  disturbance:
    enabled: false                            # the thesis' model has no external force (w = 0)
dt_ref_s: 0.05
cable:
  enabled: false                              # the thesis uses the configured (measured) cable length
