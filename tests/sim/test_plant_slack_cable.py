"""Slack-cable mode: the payload as a free point mass on a stiff spring-damper cable that only pulls."""

from __future__ import annotations

import math

import numpy as np
import pytest

from onboard import model
from onboard.model import default_vehicle
from onboard.model.layout import IDX
from sim_bridge.fidelity import FidelityConfig
from sim_bridge.plant import Plant, PlantInputError

V = default_vehicle()
G = V.gravity_m_s2
SLACK = FidelityConfig(slack_cable=True)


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


def test_with_a_stiff_cable_the_swing_period_matches_the_rigid_model():
    x0 = model.hover_state((0.0, 0.0, 1.5), (math.radians(2.0), math.radians(4.0)))
    fid_rigid = FidelityConfig(drag_scale=0.0, payload_mass_scale=10.0)
    fid_slack = FidelityConfig(drag_scale=0.0, payload_mass_scale=10.0, slack_cable=True)
    t_rigid = swing_period(Plant(V, fid_rigid, x0=x0), 5.5)
    t_slack = swing_period(Plant(V, fid_slack, x0=x0), 5.5)
    assert t_slack == pytest.approx(t_rigid, rel=0.01)


def test_a_hanging_payload_stretches_the_cable_by_its_weight_over_the_stiffness():
    plant = Plant(V, SLACK, x0=model.hover_state((0.0, 0.0, 1.5)))
    for _ in range(20):
        plant.step(np.zeros(3), 0.05)
    assert plant.cable_taut
    assert plant.cable_tension_n == pytest.approx(V.mass_payload_kg * G, rel=0.02)
    stretch = np.linalg.norm(plant.payload_pos_enu_m - plant.pos_enu_m) - V.cable_length_m
    assert stretch == pytest.approx(V.mass_payload_kg * G / SLACK.cable_stiffness_n_m, rel=0.05)
    # and the reconstructed model state says the same as the positions
    np.testing.assert_allclose(model.payload_position(plant.x, V), plant.payload_pos_enu_m, atol=1e-3)


def test_a_slack_cable_does_not_push_the_payload_falls_freely_and_the_quadrotor_rises():
    plant = Plant(V, FidelityConfig(slack_cable=True, drag_scale=0.0), x0=model.hover_state((0.0, 0.0, 1.5)))
    plant.set_payload((0.0, 0.0, 1.2), (0.0, 0.0, 0.0))   # 0.3 m below the quadrotor: cable slack
    z_q0 = plant.pos_enu_m[2]
    t = 0.2
    plant.step(np.zeros(3), t)
    assert not plant.cable_taut and plant.cable_tension_n == 0.0
    assert plant.payload_pos_enu_m[2] == pytest.approx(1.2 - 0.5 * G * t * t, abs=1e-3)
    # the thrust still carries m_q + m_l, so the unloaded quadrotor accelerates up by m_l g / m_q
    a_up = V.mass_payload_kg * G / V.mass_quad_kg
    assert plant.pos_enu_m[2] - z_q0 == pytest.approx(0.5 * a_up * t * t, rel=1e-6)
    # it falls until the cable catches it, and ends hanging at its length again
    tensions = []
    for _ in range(100):
        plant.step(np.zeros(3), 0.02)
        tensions.append(plant.cable_tension_n)
    assert max(tensions) > 2 * V.mass_payload_kg * G     # the jerk when the cable goes taut
    assert np.linalg.norm(plant.payload_pos_enu_m - plant.pos_enu_m) == pytest.approx(
        V.cable_length_m, abs=0.01)


def test_a_payload_lying_on_the_floor_is_lifted_only_once_the_quadrotor_is_a_cable_length_up():
    plant = Plant(V, SLACK)
    plant.set_payload((0.3, 0.0, 0.0))
    heights = []
    for _ in range(60):
        plant.step(np.array([0.0, 0.0, 0.8]), 0.05)
        heights.append((plant.pos_enu_m[2], plant.payload_pos_enu_m[2]))
    h = np.array(heights)
    assert np.all(h[h[:, 0] < V.cable_length_m - 0.05, 1] == 0.0)
    assert h[-1, 0] > 1.5 and h[-1, 1] > 0.5


def test_set_payload_needs_the_slack_cable_mode():
    with pytest.raises(PlantInputError):
        Plant(V, x0=model.hover_state()).set_payload((0.0, 0.0, 0.0))
