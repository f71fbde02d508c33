# Parrot Bebop 2 with an 11 g payload on a 0.77 m cable: the thesis' vehicle.
# Every number names its source in the seed thesis (Potdar 2018); errata per ../shared/SEED-NOTES.md.
name: bebop2
mass_quad_kg: 0.500            # Table II / Table 6-1 (published spec)
mass_payload_kg: 0.011         # Table II (Table 6-1 gives 11.1 g measured)
cable_length_m: 0.77           # Table II / Table 6-1
drag_quad_n_s_m: 0.28          # k_Dq, Table II, used with article eq 4 (no 1/2; erratum 4)
drag_payload_n_s2_m2: 1.77e-3  # k_Dl, Table II, article eq 5-6
gravity_m_s2: 9.81             # article eq 3
# Input model (article eq 1-3, Appendix B; report eq 7-2, 7-3, 7-4), states x_c = [x_th, x_ph, x_z].
pitch_model:                   # eq 45 / 7-2: theta_q = C x_th, u = pitch command [rad]
  A: [[-4.301, -2.877], [10.92, -10.37]]
  B: [-0.6893, -16.32]
  C: [1.763, 4.586e-3]         # 4.586e-3 as eq 45 (Section 11-2-1's 4.586e-2 is erratum 7)
pitch_model_source: "Appendix B eq 45; Table 7-3 zero +54.1, poles -7.34 +/- 4.71i"
roll_model:                    # eq 46 / 7-3: phi_q = C x_ph, u = roll command [rad]
  A: [[-2.789, -4.978], [9.302, -13.72]]
  B: [-5.41, -18.04]
  C: [1.996, -0.4657]          # sign of C[1] corrected (erratum 1): zero +32.5, DC gain 0.922
roll_model_source: "Appendix B eq 46 with erratum 1; Table 7-3 zero +32.6, poles -8.25 +/- 4.05i"
climb_model:                   # eq 7-4: climb rate zdot_model = C x_z, u = climb-rate command [m/s]
  A: [[-4.875, 1.848], [-6.062, -2.203]]
  B: [0.6029, 3.681]
  C: [4.029, -0.7253]          # vertical acceleration = C A x_z + C B u (erratum 2), F_q = m * that
climb_model_source: "report eq 7-4 (eq 47 / 7-5 replaced, erratum 2); Table 7-3 zero +93.0, poles -3.54 +/- 3.07i"
# A real climb-rate loop (ArduCopter's, the Bebop's) compensates drag: with this on, the vertical
# control force adds k_Dq * zdot_model so a held climb command is held (SEED-NOTES, "properties").
# Set false for the thesis' literal model, in which a held climb rate decays (0.74 m/s after 1 s).
climb_drag_compensation: true
# Mocap geometry (report Section 6-4-2, 7-2): suspension point relative to the tracked body origin,
# in the body frame FLU [m], and the payload marker's offset from the point mass along the cable [m].
suspension_offset_body_m: [0.0, 0.0, 0.0]
payload_marker_offset_m: 0.0
# Collision bodies (article II-D.2), used by the simulator's ground truth. The thesis gives no radii
# (only beta_o > r_c); chosen here: the Bebop 2's rotor disc half-span without hull, and a sphere with
# the payload's 0.025 m^2 cross-section (Section 6-1-1).
quad_radius_m: 0.15
payload_radius_m: 0.089
