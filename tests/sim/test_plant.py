"""The plant: the one model integrated in RK4 substeps, plus lag, parameter error, wind, wash, floor, motors."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydantic import ValidationError
from scipy.spatial.transform import Rotation

from onboard import model
from onboard.model import default_vehicle
from onboard.model.layout import IDX, XC
from sim_bridge.fidelity import FidelityConfig
from sim_bridge.plant import Plant, PlantInputError, body_to_enu_quaternion, quat_rotate

V = default_vehicle()
G = V.gravity_m_s2


def swing_period(plant: Plant, t_total: float, dt: float = 0.005) -> float:
    """Mean period from upward zero crossings of phi_l (linear interpolation between samples)."""
    ts, phis = [], []
    for _ in range(round(t_total / dt)):
        plant.step(np.zeros(3), dt)
        ts.append(plant.t_s)
        phis.append(plant.x[IDX["phi_l_rad"]])
    ph = np.asarray(phis)
    idx = np.nonzero((ph[:-1] < 0) & (ph[1:] >= 0))[0]
    t_cross = [ts[i] + (ts[i + 1] - ts[i]) * (-ph[i]) / (ph[i + 1] - ph[i]) for i in idx]
    return float(np.mean(np.diff(t_cross)))


def test_plant_without_fidelity_effects_is_the_model_stepped_in_5_ms_rk4_substeps():
    x0 = model.hover_state((0.0, 0.0, 1.2), (0.1, -0.05), (0.3, 0.0, 0.1))
    plant = Plant(V, x0=x0)
    x = x0.copy()
    rng = np.random.default_rng(1)
    for _ in range(20):
        u = rng.uniform(-0.2, 0.2, 3)
        plant.step(u, 0.05)
        for _ in range(10):
            x = model.step(x, u, 0.005, "rk4", V)
    np.testing.assert_allclose(plant.x, x, rtol=0, atol=1e-12)
    assert plant.substeps_taken == 200
    assert plant.t_s == pytest.approx(1.0)
    assert plant.last_substep_s == pytest.approx(0.005)


def test_no_substep_is_longer_than_5_ms():
    with pytest.raises(ValidationError):
        FidelityConfig(max_substep_s=0.006)
    plant = Plant(V, FidelityConfig(max_substep_s=0.004), x0=model.hover_state())
    plant.step(np.zeros(3), 0.0123)
    assert plant.substeps_taken == 4
    assert plant.last_substep_s == pytest.approx(0.0123 / 4)
    assert plant.last_substep_s <= 0.004


def test_plant_rejects_malformed_inputs():
    plant = Plant(V, x0=model.hover_state())
    with pytest.raises(PlantInputError):
        plant.step(np.array([0.0, np.nan, 0.0]), 0.01)
    with pytest.raises(PlantInputError):
        plant.step(np.zeros(3), 0.0)
    with pytest.raises(PlantInputError):
        Plant(V, x0=np.zeros(5))


def test_actuation_lag_delays_the_whole_response_by_exactly_the_lag():
    lag, dt = 0.1, 0.01
    x0 = model.hover_state((0.0, 0.0, 1.0))
    prompt = Plant(V, x0=x0)
    late = Plant(V, FidelityConfig(actuation_lag_s=lag), x0=x0)
    hist_prompt, hist_late = [], []
    for k in range(150):
        u = np.array([math.radians(10), math.radians(-5), 0.3]) if k * dt >= 0.2 else np.zeros(3)
        prompt.step(u, dt)
        late.step(u, dt)
        hist_prompt.append(prompt.x)
        hist_late.append(late.x)
    shift = round(lag / dt)
    np.testing.assert_allclose(np.array(hist_late[shift:]), np.array(hist_prompt[:-shift]), atol=1e-9)
    # before the delayed command arrives the lagged vehicle still hovers
    np.testing.assert_allclose(hist_late[int(0.3 / dt) - 1][XC], 0.0, atol=1e-12)
    assert np.abs(hist_prompt[int(0.3 / dt) - 1][XC]).max() > 1e-3


def test_a_lag_that_is_not_a_multiple_of_the_step_switches_the_input_exactly_on_time():
    x0 = model.hover_state((0.0, 0.0, 1.0))
    late = Plant(V, FidelityConfig(actuation_lag_s=0.037), x0=x0)
    late.step(np.array([0.2, 0.0, 0.0]), 0.05)
    late.step(np.zeros(3), 0.1)
    # the command is executed over [0.037, 0.087) exactly; the plant also splits at its step ends
    x = x0.copy()
    for h, u in ((0.037, 0.0), (0.013, 0.2), (0.037, 0.2), (0.063, 0.0)):
        n = math.ceil(h / 0.005 - 1e-9)
        for _ in range(n):
            x = model.step(x, np.array([u, 0.0, 0.0]), h / n, "rk4", V)
    np.testing.assert_allclose(late.x, x, atol=1e-12)
    np.testing.assert_array_equal(late.applied_input, 0.0)


@pytest.mark.parametrize(("mass_scale", "length_scale"), [(1.0, 1.0), (20.0, 1.0), (1.0, 0.5)])
def test_payload_mass_and_cable_length_errors_change_the_free_swing_period_as_predicted(
        mass_scale: float, length_scale: float):
    fid = FidelityConfig(payload_mass_scale=mass_scale, cable_length_scale=length_scale, drag_scale=0.0)
    plant = Plant(V, fid, x0=model.hover_state((0.0, 0.0, 1.5), (0.0, math.radians(3.0))))
    truth = plant.vehicle
    assert truth.mass_payload_kg == pytest.approx(V.mass_payload_kg * mass_scale)
    assert plant.nominal_vehicle is V
    ell, mq, m = truth.cable_length_m, truth.mass_quad_kg, truth.mass_total_kg
    expected = 2 * math.pi * math.sqrt(ell * mq / (G * m))   # small-angle, quadrotor free to recoil
    assert swing_period(plant, 6.0) == pytest.approx(expected, rel=3e-3)


def test_mean_wind_pushes_the_quadrotor_with_drag_force_kdq_times_wind_and_it_drifts_with_it():
    wind = np.array([0.8, -0.4, 0.0])
    plant = Plant(V, FidelityConfig(wind_mean_enu_m_s=tuple(wind)), x0=model.hover_state((0, 0, 1.5)))
    plant.step(np.zeros(3), 0.005)
    w = plant.last_disturbance_n
    np.testing.assert_allclose(w[0:3], V.drag_quad_n_s_m * wind, atol=1e-12)
    np.testing.assert_allclose(w[3:6], V.drag_payload_n_s2_m2 * np.linalg.norm(wind) * wind, atol=1e-12)
    # the initial acceleration of the whole system is the total wind force over the total mass
    plant.step(np.zeros(3), 0.045)
    a0 = plant.vel_enu_m_s[:2] / plant.t_s
    np.testing.assert_allclose(a0, (w[0:2] + w[3:5]) / V.mass_total_kg, rtol=0.03)
    for _ in range(300):
        plant.step(np.zeros(3), 0.05)
    # terminal velocity: the wind itself, plus the payload's k_Dl |v|^2 / k_Dq increment (<1 %)
    np.testing.assert_allclose(plant.vel_enu_m_s[:2], wind[:2], rtol=0.01)


def test_no_wind_means_no_disturbance_and_gusts_are_seeded_with_the_configured_spread():
    calm = Plant(V, x0=model.hover_state())
    calm.step(np.zeros(3), 0.05)
    assert not calm.last_disturbance_n.any()
    fid = FidelityConfig(wind_gust_std_m_s=0.5, wind_gust_tau_s=0.3)
    runs = []
    for seed in (7, 7, 8):
        p = Plant(V, fid, seed=seed, x0=model.hover_state((0, 0, 1.5)))
        ws = []
        for _ in range(1500):
            p.step(np.zeros(3), 0.05)
            ws.append(p.wind_enu_m_s)
        runs.append(np.array(ws))
    np.testing.assert_array_equal(runs[0], runs[1])
    assert not np.allclose(runs[0], runs[2])
    gust = np.concatenate([runs[0], runs[2]])
    assert np.std(gust, axis=0) == pytest.approx([0.5] * 3, rel=0.2)
    assert np.abs(np.mean(gust, axis=0)).max() < 0.15
    lag1 = np.mean([np.corrcoef(r[:-1, i], r[1:, i])[0, 1] for r in runs[::2] for i in range(3)])
    assert lag1 == pytest.approx(math.exp(-0.05 / 0.3), abs=0.05)   # OU correlation over one step


def test_rotor_wash_pushes_the_payload_down_and_the_system_sinks_by_force_over_mass():
    f = 0.05
    plant = Plant(V, FidelityConfig(rotor_wash_force_n=f, drag_scale=0.0, climb_loop_rejection_tau_s=None),
                  x0=model.hover_state((0, 0, 1.5)))
    plant.step(np.zeros(3), 0.2)
    assert plant.last_disturbance_n[5] == pytest.approx(-f)
    assert plant.vel_enu_m_s[2] == pytest.approx(-f / V.mass_total_kg * 0.2, rel=1e-3)
    plant.motors_on = False
    plant.step(np.zeros(3), 0.01)
    assert plant.last_disturbance_n[5] == 0.0


@pytest.mark.parametrize("tau", [0.5, None])
def test_the_autopilots_climb_loop_rejects_a_steady_updraft_that_the_climb_model_alone_integrates(tau):
    """0.5 m/s of updraft (0.14 N up) and the rotor wash (0.05 N down) with a zero climb command: without the
    loop the identified climb model drifts at the net force over the drag, f / k_Dq (0.32 m/s), for as long as
    the force lasts; with it the net force is cancelled within a few tau (the velocity gained meanwhile, about
    f tau / m, is the planner's to take out with a climb command)."""
    fid = FidelityConfig(wind_mean_enu_m_s=(0.0, 0.0, 0.5), rotor_wash_force_n=0.05, climb_loop_rejection_tau_s=tau)
    plant = Plant(V, fid, x0=model.hover_state((0, 0, 1.5)))
    vz = {}
    for k in range(1, 201):
        plant.step(np.zeros(3), 0.05)
        vz[k] = plant.vel_enu_m_s[2]
    f = V.drag_quad_n_s_m * 0.5 - 0.05
    if tau is None:
        assert vz[200] == pytest.approx(f / V.drag_quad_n_s_m, rel=0.05)
    else:
        assert abs(vz[200] - vz[100]) < 0.01
        assert abs(vz[200]) < 1.2 * f * tau / V.mass_total_kg


def test_with_motors_off_an_airborne_vehicle_falls_freely_and_then_rests_on_the_floor():
    fid = FidelityConfig(drag_scale=0.0)
    x0 = model.hover_state((0.5, 0.0, 2.0), (0.0, 0.1))
    plant = Plant(V, fid, x0=x0)
    plant.step(np.array([0.2, 0.1, 0.5]), 0.3)           # some input-model state, then cut the motors
    m_q, m_l = V.mass_quad_kg, V.mass_payload_kg

    def z_cm() -> float:
        return float(m_q * plant.pos_enu_m[2] + m_l * plant.payload_pos_enu_m[2]) / (m_q + m_l)

    def vz_cm() -> float:
        return float(m_q * plant.vel_enu_m_s[2] + m_l * plant.payload_vel_enu_m_s[2]) / (m_q + m_l)

    z1, vz1 = z_cm(), vz_cm()
    plant.motors_on = False
    plant.step(np.array([0.2, 0.1, 0.5]), 0.3)
    # the centre of mass falls freely (the swinging dumbbell's internal forces cancel)
    assert z_cm() == pytest.approx(z1 + vz1 * 0.3 - 0.5 * G * 0.3**2, abs=1e-6)
    assert vz_cm() == pytest.approx(vz1 - G * 0.3, abs=1e-6)
    for _ in range(40):
        plant.step(np.array([0.0, 0.0, 1.0]), 0.05)
    assert plant.on_ground and plant.pos_enu_m[2] == 0.0
    np.testing.assert_array_equal(plant.vel_enu_m_s, 0.0)
    np.testing.assert_array_equal(plant.x[XC], 0.0)
    assert plant.payload_pos_enu_m[2] == 0.0
    # motors on again: the same climb command lifts it off
    plant.motors_on = True
    for _ in range(20):
        plant.step(np.array([0.0, 0.0, 1.0]), 0.05)
    assert plant.pos_enu_m[2] > 0.3


def test_on_the_floor_with_motors_on_and_no_climb_command_it_stays_put():
    plant = Plant(V)
    for _ in range(20):
        plant.step(np.array([0.1, 0.0, 0.0]), 0.05)
    assert plant.on_ground
    np.testing.assert_array_equal(plant.pos_enu_m, 0.0)
    assert plant.payload_pos_enu_m[2] == 0.0 and not plant.cable_taut


@pytest.mark.parametrize(("roll", "pitch", "yaw"), [(0.0, 0.2, 0.0), (0.2, 0.0, 0.0), (-0.1, 0.15, 1.0)])
def test_the_attitude_quaternion_tilts_the_thrust_axis_along_the_models_control_force(
        roll: float, pitch: float, yaw: float):
    q = body_to_enu_quaternion(roll, pitch, yaw)
    thrust_axis = quat_rotate(q, np.array([0.0, 0.0, 1.0]))
    m = V.mass_total_kg
    f_u = np.array([m * G * math.tan(pitch) / math.cos(roll), -m * G * math.tan(roll), m * G])  # eq 3
    np.testing.assert_allclose(thrust_axis, f_u / np.linalg.norm(f_u), atol=1e-12)
    ref = Rotation.from_euler("XYZ", [roll, pitch, yaw]).as_matrix()
    np.testing.assert_allclose(Rotation.from_quat(np.roll(q, -1)).as_matrix(), ref, atol=1e-12)
    heading = quat_rotate(q, np.array([1.0, 0.0, 0.0]))
    assert math.atan2(heading[1], heading[0]) == pytest.approx(yaw, abs=0.05)


def test_a_positive_pitch_command_tilts_the_plants_thrust_axis_towards_plus_x():
    plant = Plant(V, x0=model.hover_state((0, 0, 1.5)))
    plant.step(np.array([math.radians(10), math.radians(10), 0.0]), 1.0)
    roll, pitch, _ = plant.attitude_rad
    assert pitch > math.radians(8) and roll > math.radians(8)
    axis = quat_rotate(plant.q_wxyz_body_to_enu, np.array([0.0, 0.0, 1.0]))
    assert axis[0] > 0.1 and axis[1] < -0.1
    assert plant.vel_enu_m_s[0] > 0.2 and plant.vel_enu_m_s[1] < -0.2
