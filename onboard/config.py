"""The onboard process's configuration (``mavp onboard --config FILE``): a strict schema.

Example (every key optional)::

    vehicle: bebop2                     # configs/vehicles/<name>.yaml or a path
    namespace: mavp1                    # Zenoh namespace mavp/<namespace>/...
    link: udpin://127.0.0.1:14550       # the autopilot link (serial:///dev/ttyAMA0:921600 on hardware)
    zenoh_listen: [tcp/127.0.0.1:0]     # reachable for the goal/cmd queryables (mavp.zenoh_config)
    zenoh_connect: [tcp/127.0.0.1:7447]
    rate_hz: 20                         # control loop rate (1 / planner dt)
    planner: default                    # configs/planner/<name>.yaml or a path
    planner_overrides: {horizon: 18}    # PlannerConfig fields changed for this run
    estimator: kinematic                # configs/estimator/<name>.yaml or a path (`default`: the bench-matched one)
    failsafe: {mocap_hold_after_s: 0.2} # onboard.safety.fsm.FailsafeConfig
    guided_mode: GUIDED                 # or GUIDED_NOGPS
    forward_mocap_hz: 40                # VISION_POSITION_ESTIMATE to the autopilot's EKF (0: off)
    goal_tolerance_m: 0.2               # "reached" (thesis V: distance stays below 0.2 m)
    actuation_lag_s: 0.0                # known command-to-effect delay: plan from the state predicted this far
    use_disturbance_estimate: true      # the estimated external force enters the planner's model
    log: runs/onboard.mcap              # the flight log (MCAP)
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Literal

from pydantic import Field, field_validator

from mavp.schema import StrictModel, load_yaml
from mavp.wire import check_name
from onboard.safety.fsm import FailsafeConfig


class OnboardConfig(StrictModel):
    vehicle: str = "bebop2"
    namespace: str = "mavp1"
    link: str = "udpin://127.0.0.1:14550"
    zenoh_listen: tuple[str, ...] = ("tcp/127.0.0.1:0",)
    zenoh_connect: tuple[str, ...] = ("tcp/127.0.0.1:7447",)
    rate_hz: float = Field(20.0, gt=0.0, le=200.0)
    planner: str = "default"
    planner_overrides: dict[str, Any] = Field(default_factory=dict)
    planner_budget_fraction: float | None = Field(
        0.7, gt=0.0, le=1.0, description="real time: each planner solve gets this fraction of the control period "
        "(unless the planner config sets solver.time_budget_s); the scout then tries as many of its starts as fit "
        "and the rest in the following periods. Lock-step solves run to completion, so a seed repeats; None: no "
        "budget in real time either")
    mocap_keep_latest: int | None = Field(
        128, ge=1, le=100_000, description="real time: mocap poses wait in a Zenoh ring of this many newest "
        "samples (about 13 frames of 10 bodies), and of what waits only the newest pose of each body is used; a "
        "process that falls behind drops old poses and its estimate stays current (mavp.wire.MocapSubscriber). "
        "Lock-step takes every pose; None: every pose in "
        "real time too, on Zenoh's thread (can fall seconds behind on a loaded machine)")
    estimator: str = "kinematic"
    failsafe: FailsafeConfig = Field(default_factory=lambda: FailsafeConfig())
    guided_mode: Literal["GUIDED", "GUIDED_NOGPS"] = "GUIDED"
    forward_mocap_hz: float = Field(40.0, ge=0.0, le=100.0)
    goal_tolerance_m: float = Field(0.2, gt=0.0)
    actuation_lag_s: float = Field(
        0.0, ge=0.0, le=0.5, description="known delay from sending a setpoint to its effect on the vehicle [s] "
        "(measure it: `mavp identify`). The planner then plans from the estimate predicted this far ahead with "
        "the setpoints already sent, and the estimator applies each setpoint this much later; 0: no compensation")
    use_disturbance_estimate: bool = Field(
        True, description="hand the estimator's external-force estimate to the planner's model (offset-free "
        "MPC: no steady offset under wind or an unmodelled payload mass); false: the thesis' model, no force")
    hold_yaw_ned_deg: float | None = Field(None, description="heading to hold; None: the heading at start")
    link_signing_key_hex: str | None = Field(None, description="MAVLink 2 signing key (64 hex chars)")
    log: str | None = "runs/onboard.mcap"
    lockstep: bool = False
    ekf_origin_lat_lon_alt: tuple[float, float, float] | None = Field(
        None, description="sent once as SET_GPS_GLOBAL_ORIGIN [deg, deg, m AMSL]: ArduPilot without GPS needs an "
        "EKF origin before GUIDED works (deploy/ardupilot/mocap-guided.param); None: send nothing")
    inject_planner_overrun: tuple[tuple[float, float, float], ...] = Field(
        (), description="fault injection (tests, `mavp sim` faults): [start_s, end_s, extra_ms] windows on the "
        "mocap clock in which each planner step is delayed by extra_ms")
    inject_planner_error: tuple[tuple[float, float], ...] = Field(
        (), description="fault injection (tests, `mavp sim` faults): [start_s, end_s] windows on the mocap clock "
        "in which each planner step raises")

    def planner_budget_s(self, planner_time_budget_s: float | None) -> float | None:
        """The budget the loop hands each planner solve: ``planner_budget_fraction`` of the period in real time,
        unless the planner config has its own (``planner_time_budget_s``, which then applies); lock-step: none
        (the planner config's, if any, still applies inside the planner)."""
        if self.lockstep or self.planner_budget_fraction is None or planner_time_budget_s is not None:
            return None
        return self.planner_budget_fraction / self.rate_hz

    @field_validator("namespace")
    @classmethod
    def _ns(cls, v: str) -> str:
        return check_name(v, "namespace")

    @field_validator("link_signing_key_hex")
    @classmethod
    def _key(cls, v: str | None) -> str | None:
        if v is not None:
            try:
                raw = bytes.fromhex(v)
            except ValueError:
                raise ValueError("link_signing_key_hex must be hex digits") from None
            if len(raw) != 32:
                raise ValueError("link_signing_key_hex must hold 32 bytes (64 hex digits)")
        return v


def load_onboard_config(path: str | Path | None) -> OnboardConfig:
    return OnboardConfig() if path is None else load_yaml(OnboardConfig, path)
