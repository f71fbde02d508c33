"""Per-run simulator fidelity: the effects the planner does not know, each off (zero) by default.

One :class:`FidelityConfig` describes how the simulated world differs from the planner's model and how
the emulated motion capture sees it. Everything defaults to "the plant is the one model, integrated with
RK4 in 5 ms substeps, and the mocap is perfect, 120 Hz, without latency"; a scenario turns effects on::

    fidelity:
      actuation_lag_s: 0.10          # article V-C: stable with 0.10 s, unstable at 0.15 s
      payload_mass_scale: 1.5
      wind_mean_enu_m_s: [0.5, 0.0, 0.0]
      wind_gust_std_m_s: 0.3
      slack_cable: true
      mocap: {position_noise_std_m: 3.0e-3, latency_s: 0.01, dropout_probability: 0.01}

Units are in the field names; the physics behind each field is documented in :mod:`sim_bridge.plant`
and :mod:`sim_bridge.mocap`.
"""

from __future__ import annotations

import numpy as np
from pydantic import Field, field_validator

from mavp.schema import StrictModel
from onboard.model import VehicleParams

MAX_SUBSTEP_S = 0.005
Vec3 = tuple[float, float, float]


class MocapConfig(StrictModel):
    """Emulated motion capture (thesis Section 6-4-2 / 11: OptiTrack at 120 Hz, sigma ~ 3e-3 m)."""

    rate_hz: float = Field(default=120.0, gt=0, le=1000, description="frame rate [Hz]")
    position_noise_std_m: float = Field(default=0.0, ge=0, description="white noise per axis [m]")
    orientation_noise_std_rad: float = Field(
        default=0.0, ge=0, description="white rotation-vector noise per body axis [rad]")
    latency_s: float = Field(default=0.0, ge=0, description="delivery delay after the stamp [s]")
    dropout_probability: float = Field(default=0.0, ge=0, le=1, description="whole frame lost [-]")
    body_dropout_probability: float = Field(
        default=0.0, ge=0, le=1, description="one body missing from a delivered frame (occlusion) [-]")
    outages_s: tuple[tuple[float, float], ...] = Field(
        default=(), description="scheduled outages [start, end) on the mocap clock [s]: no frames")
    track_obstacles: bool = Field(default=True, description="publish every person/obstacle as a body")
    # scheduled faults (issue 8's fault injection; mavp.sim.faults maps a scenario's `faults:` onto these)
    latency_spikes_s: tuple[tuple[float, float, float], ...] = Field(
        default=(), description="[start, end) windows and their extra latency [s, s, s]; delivery stays in order")
    body_outages: tuple[tuple[str, float, float], ...] = Field(
        default=(), description="[body, start, end): one body (e.g. a person) unseen in that window [s]")
    nan_frames_s: tuple[float, ...] = Field(
        default=(), description="the first frame at or after each time carries a NaN vehicle position")

    @field_validator("outages_s")
    @classmethod
    def _ordered(cls, v: tuple[tuple[float, float], ...]) -> tuple[tuple[float, float], ...]:
        for start, end in v:
            if not end > start:
                raise ValueError(f"outage [{start}, {end}) must end after it starts")
        return v


class FidelityConfig(StrictModel):
    """How the simulated vehicle differs from the planner's model (all effects off by default)."""

    max_substep_s: float = Field(default=MAX_SUBSTEP_S, gt=0, le=MAX_SUBSTEP_S,
                                 description="longest RK4 substep of the plant [s] (<= 5 ms)")
    actuation_lag_s: float = Field(default=0.0, ge=0, le=2.0,
                                   description="pure delay between command and execution [s]")
    payload_mass_scale: float = Field(default=1.0, gt=0, description="true m_l / nominal m_l [-]")
    cable_length_scale: float = Field(default=1.0, gt=0, description="true l / nominal l [-]")
    drag_scale: float = Field(default=1.0, ge=0, description="true k_Dq, k_Dl / nominal [-]")
    wind_mean_enu_m_s: Vec3 = Field(default=(0.0, 0.0, 0.0), description="mean wind, ENU [m/s]")
    wind_gust_std_m_s: float = Field(default=0.0, ge=0,
                                     description="stationary std of the gust, per ENU axis [m/s]")
    wind_gust_tau_s: float = Field(default=2.0, gt=0, description="gust correlation time [s]")
    climb_loop_rejection_tau_s: float | None = Field(
        default=0.5, gt=0, description="the autopilot's climb-rate loop (ArduCopter's vertical velocity PID) "
        "cancels the vertical external force on the system (a vertical gust, the rotor wash) with this time "
        "constant [s], as its integrator does; None: no rejection (the identified climb model alone, in which "
        "a steady vertical force f makes the vehicle drift at f / k_Dq on top of the commanded climb rate)")
    rotor_wash_force_n: float = Field(default=0.0, ge=0,
                                      description="downward force of the rotor wash on the payload [N]")
    slack_cable: bool = Field(default=False,
                              description="payload as a free point mass on a spring-damper cable")
    cable_stiffness_n_m: float = Field(default=500.0, gt=0, description="cable spring constant [N/m]")
    cable_damping_n_s_m: float = Field(default=0.5, ge=0, description="cable damper along it [N s/m]")
    mocap: MocapConfig = Field(default_factory=MocapConfig)

    def true_vehicle(self, nominal: VehicleParams) -> VehicleParams:
        """The vehicle the plant simulates: the nominal one with the parameter errors applied."""
        if (self.payload_mass_scale, self.cable_length_scale, self.drag_scale) == (1.0, 1.0, 1.0):
            return nominal
        return nominal.replace(
            mass_payload_kg=nominal.mass_payload_kg * self.payload_mass_scale,
            cable_length_m=nominal.cable_length_m * self.cable_length_scale,
            drag_quad_n_s_m=nominal.drag_quad_n_s_m * self.drag_scale,
            drag_payload_n_s2_m2=nominal.drag_payload_n_s2_m2 * self.drag_scale,
        )

    @property
    def wind_mean(self) -> np.ndarray:
        return np.asarray(self.wind_mean_enu_m_s, float)
