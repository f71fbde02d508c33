"""Names and index ranges of the model's state, input and disturbance vectors (article eq 15).

x (16) = [x_c (6), q (5), q_dot (5)] in the thesis' order:
  x_c   = [x_theta_1, x_theta_2, x_phi_1, x_phi_2, x_z_1, x_z_2]   input-model states (eq 2)
  q     = [x_q, y_q, z_q, theta_l, phi_l]                         configuration, ENU [m], [rad] (eq 14)
  q_dot = time derivative of q                                    [m/s], [rad/s]
u (3) = [pitch_cmd_rad, roll_cmd_rad, climb_rate_cmd_m_s]          (article II-B.1)
w (6) = [external force on the quadrotor (3), on the payload (3)], ENU [N]: the simulator's wind and
        rotor wash; zero in the planner and the estimators.

Bare vectors live only inside solvers; everything else slices through these names.
"""

from __future__ import annotations

STATE_NAMES: tuple[str, ...] = (
    "x_theta_1", "x_theta_2", "x_phi_1", "x_phi_2", "x_z_1", "x_z_2",
    "x_q_m", "y_q_m", "z_q_m", "theta_l_rad", "phi_l_rad",
    "vx_q_m_s", "vy_q_m_s", "vz_q_m_s", "theta_l_dot_rad_s", "phi_l_dot_rad_s",
)
INPUT_NAMES: tuple[str, ...] = ("pitch_cmd_rad", "roll_cmd_rad", "climb_rate_cmd_m_s")
DISTURBANCE_NAMES: tuple[str, ...] = (
    "f_quad_x_n", "f_quad_y_n", "f_quad_z_n", "f_payload_x_n", "f_payload_y_n", "f_payload_z_n",
)

NX = len(STATE_NAMES)
NU = len(INPUT_NAMES)
NW = len(DISTURBANCE_NAMES)

IDX = {name: i for i, name in enumerate(STATE_NAMES)}

XC = slice(0, 6)          # input-model states
X_PITCH = slice(0, 2)
X_ROLL = slice(2, 4)
X_CLIMB = slice(4, 6)
Q = slice(6, 11)          # configuration q
QD = slice(11, 16)        # its rate q_dot
POS = slice(6, 9)         # quadrotor position, ENU [m]
SWING = slice(9, 11)      # [theta_l, phi_l] [rad]
VEL = slice(11, 14)       # quadrotor velocity, ENU [m/s]
SWING_RATE = slice(14, 16)
XQ = slice(6, 16)         # mechanical state x_q = [q, q_dot]
