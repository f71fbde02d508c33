"""The bridge's configuration file (``mavp bridge --config FILE``), a strict schema.

Example (every key optional)::

    vehicle: bebop2                    # configs/vehicles/<name>.yaml, or a path
    vehicle_name: sim                  # Zenoh namespace: mavp/<vehicle_name>/mocap/<body>
    start_pos_enu_m: [-2.0, 0.0, 0.0]  # on the floor (z = 0); z > 0 starts hovering (motors on, disarmed
                                       # vehicles fall: arm first)
    initial_yaw_ned_deg: 90.0          # 90: nose east, the thesis model's body x axis
    origin: {lat_deg: 51.99, lon_deg: 4.377, alt_m: 0.0}   # GLOBAL_POSITION_INT of ENU (0, 0, 0)
    fidelity: {actuation_lag_s: 0.1, mocap: {rate_hz: 120}}  # sim_bridge.fidelity.FidelityConfig
    world:                             # sim_bridge.world.WorldSpec
      workspace: {min_m: [-3, -1.5, 0], max_m: [3, 1.5, 2.6]}
      obstacles: [{name: person1, kind: random_walk}]
    zenoh_listen: [tcp/127.0.0.1:7447] # no endpoints: no Zenoh, no mocap publishing
    zenoh_connect: []
    params: {GUID_TIMEOUT: 1.0}        # parameter overrides (sim_bridge.params)
    sim_dt_s: 0.01                     # autopilot / physics step (split at mocap frame times)
    lockstep_period_s: 0.05            # simulated time per lock-step "step"
    max_tilt_deg: 30.0                 # the model's tilt limit (ANGLE_MAX may lower it)
    signing_key_hex: null              # MAVLink 2 signing key, 64 hex digits (or --signing-key-file)
    initial_swing_rad: [0.1, -0.05]    # (theta_l, phi_l) set at the mission start (see below); null: none
    world_starts_with_mission: false   # obstacles stand still (world clock stopped) until the mission start

The *mission start* is the first physics step in which the airborne, armed vehicle flies under attitude
control (GUIDED angle sub-mode: the companion computer's first SET_ATTITUDE_TARGET after its take-off,
i.e. when its planner takes over). That is where the thesis' simulations begin (article V-A1: "starts at
(-2, 0, 1.1) with a randomised initial swing"), so a scenario can start its people and its swing there.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field, field_validator

from mavp.schema import StrictModel
from mavp.wire import check_name
from onboard.link.session import parse_signing_key
from sim_bridge.fidelity import FidelityConfig
from sim_bridge.params import SPECS
from sim_bridge.world import WorldSpec

Vec3 = tuple[float, float, float]


class OriginConfig(StrictModel):
    """Geodetic position of the ENU origin (the TU Delft Cyber Zoo, approximately, by default)."""

    lat_deg: float = Field(default=51.9906, ge=-89.0, le=89.0)
    lon_deg: float = Field(default=4.3767, ge=-180.0, le=180.0)
    alt_m: float = Field(default=0.0, description="AMSL altitude of the floor [m]")


class BridgeConfig(StrictModel):
    """Everything the bridge process needs besides its command line."""

    vehicle: str = Field(default="bebop2", description="vehicle file name or path")
    vehicle_name: str = Field(default="sim", description="Zenoh namespace of this vehicle")
    start_pos_enu_m: Vec3 = (0.0, 0.0, 0.0)
    initial_yaw_ned_deg: float = Field(default=90.0, ge=-360.0, le=360.0)
    origin: OriginConfig = Field(default_factory=OriginConfig)
    fidelity: FidelityConfig = Field(default_factory=FidelityConfig)
    world: WorldSpec = Field(default_factory=WorldSpec)
    zenoh_listen: tuple[str, ...] = ()
    battery_low_at_s: float | None = Field(
        default=None, ge=0, description="fault: SYS_STATUS reports 10 % battery from this simulated time on [s]")
    pushes: tuple[tuple[float, float, float, float, float], ...] = Field(
        default=(), description="fault: [start, end) windows of an external force on the quadrotor, "
        "[s, s, N, N, N] (ENU)")
    mocap_topic: Literal["vehicle", "sim"] = Field(
        default="vehicle", description="publish mocap on mavp/<v>/mocap/<body> (as a mocap system feeding "
        "the onboard side directly) or on mavp/sim/<v>/mocap/<body> (for `mavp ground` to republish)")
    zenoh_connect: tuple[str, ...] = ()
    params: dict[str, float] = Field(default_factory=dict)
    sim_dt_s: float = Field(default=0.01, gt=0.0, le=0.05)
    lockstep_period_s: float = Field(default=0.05, gt=0.0, le=1.0)
    max_tilt_deg: float = Field(default=30.0, gt=0.0, le=60.0)
    signing_key_hex: str | None = Field(default=None, description="MAVLink 2 signing key (64 hex digits); "
                                        "on: unsigned, badly signed and replayed frames are refused")
    initial_swing_rad: tuple[float, float] | None = Field(
        default=None, description="(theta_l, phi_l) [rad] given to the payload, at rest, at the mission start")
    world_starts_with_mission: bool = Field(
        default=False, description="obstacle motion (the world clock) starts at the mission start, not t = 0")

    @field_validator("vehicle_name")
    @classmethod
    def _name(cls, v: str) -> str:
        return check_name(v, "vehicle_name")

    @field_validator("params")
    @classmethod
    def _known_params(cls, v: dict[str, float]) -> dict[str, float]:
        known = {s.name for s in SPECS}
        unknown = sorted(set(v) - known)
        if unknown:
            raise ValueError(f"unknown parameter(s) {unknown}; known: {', '.join(sorted(known))}")
        return v

    @field_validator("signing_key_hex")
    @classmethod
    def _key(cls, v: str | None) -> str | None:
        if v is not None:
            parse_signing_key(v)
        return v

    @field_validator("zenoh_listen", "zenoh_connect")
    @classmethod
    def _endpoints(cls, v: tuple[str, ...]) -> tuple[str, ...]:
        for ep in v:
            if not ep.startswith(("tcp/", "udp/", "tls/", "quic/")):
                raise ValueError(f"zenoh endpoint {ep!r} must look like tcp/127.0.0.1:7447")
        return v
