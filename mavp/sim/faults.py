"""Fault injection for ``mavp sim``: a scenario's ``faults:`` schedule, and who carries each fault out.

Each fault names its simulated start time ``at_s`` (on the mocap clock = simulated time from the
simulator's start; the take-off to the start point takes ~1–2 s) and, where it applies, a duration.
``SAFETY.md`` lists each with its expected behaviour and the test that checks it.

| kind | carried out by | parameters |
| --- | --- | --- |
| ``mocap_dropout`` | the simulated mocap system (no frames) | ``duration_s`` (null: permanent) |
| ``mocap_latency_spike`` | the simulated mocap system | ``duration_s``, ``extra_latency_s`` |
| ``track_lost`` | the simulated mocap system (one body unseen) | ``body``, ``duration_s`` |
| ``mocap_nan`` | the simulated mocap system (one frame with a NaN position) | — |
| ``low_battery`` | the simulated autopilot (SYS_STATUS reports 10 %) | — |
| ``planner_overrun`` | the onboard process (each planner step delayed) | ``duration_s``, ``extra_ms`` |
| ``planner_error`` | the onboard process (each planner step raises) | ``duration_s`` |
| ``ground_link_lost`` | ``mavp sim`` kills the ground process | — |
| ``onboard_restart`` | ``mavp sim`` kills the onboard process, restarts it after ``duration_s`` | ``duration_s`` |
| ``leave_guided`` | ``mavp sim`` switches the autopilot to LOITER, as a pilot's RC would | — |
| ``push`` | the simulated plant (a force on the quadrotor: a gust, a hand) | ``duration_s``, ``force_n`` |
"""

from __future__ import annotations

import math
from typing import Any, Literal

from pydantic import Field, model_validator

from mavp.schema import StrictModel

FaultKind = Literal["mocap_dropout", "mocap_latency_spike", "track_lost", "mocap_nan", "low_battery",
                    "planner_overrun", "planner_error", "ground_link_lost", "onboard_restart", "leave_guided", "push"]
PROCESS_FAULTS = ("ground_link_lost", "onboard_restart", "leave_guided")


class FaultSpec(StrictModel):
    kind: FaultKind
    at_s: float = Field(ge=0, description="simulated time the fault starts [s]")
    duration_s: float | None = Field(None, gt=0, description="how long it lasts [s]; null: to the end")
    body: str | None = Field(None, description="track_lost: the mocap body (a person's name)")
    extra_latency_s: float = Field(0.3, gt=0, description="mocap_latency_spike: added delivery delay [s]")
    extra_ms: float = Field(80.0, gt=0, description="planner_overrun: added time per planner step [ms]")
    force_n: tuple[float, float, float] = Field((0.0, 0.0, 0.0), description="push: force on the quadrotor, "
                                                "ENU [N] (each |component| <= 20)")

    @model_validator(mode="after")
    def _complete(self) -> FaultSpec:
        if self.kind == "track_lost" and not self.body:
            raise ValueError("a track_lost fault needs `body` (the person's mocap name)")
        if any(not math.isfinite(v) or abs(v) > 20.0 for v in self.force_n):
            raise ValueError(f"force_n components must be finite and within +-20 N, got {self.force_n}")
        timed = ("mocap_latency_spike", "planner_overrun", "planner_error", "track_lost", "onboard_restart", "push")
        if self.kind in timed and self.duration_s is None:
            raise ValueError(f"a {self.kind} fault needs duration_s")
        return self

    @property
    def end_s(self) -> float:
        return math.inf if self.duration_s is None else self.at_s + self.duration_s


def apply_to_configs(faults: tuple[FaultSpec, ...], bridge: dict[str, Any], onboard: dict[str, Any]) -> None:
    """Write the faults carried out by the simulator and by the onboard process into their configs."""
    mocap = bridge.setdefault("fidelity", {}).setdefault("mocap", {})
    big = 1.0e9  # "to the end" in a finite number, for YAML
    for f in faults:
        end = f.end_s if math.isfinite(f.end_s) else big
        if f.kind == "mocap_dropout":
            mocap["outages_s"] = [*mocap.get("outages_s", []), [f.at_s, end]]
        elif f.kind == "mocap_latency_spike":
            mocap["latency_spikes_s"] = [*mocap.get("latency_spikes_s", []), [f.at_s, end, f.extra_latency_s]]
        elif f.kind == "track_lost":
            mocap["body_outages"] = [*mocap.get("body_outages", []), [f.body, f.at_s, end]]
        elif f.kind == "mocap_nan":
            mocap["nan_frames_s"] = [*mocap.get("nan_frames_s", []), f.at_s]
        elif f.kind == "push":
            bridge["pushes"] = [*bridge.get("pushes", []), [f.at_s, end, *f.force_n]]
        elif f.kind == "low_battery":
            bridge["battery_low_at_s"] = f.at_s
        elif f.kind == "planner_overrun":
            onboard["inject_planner_overrun"] = [*onboard.get("inject_planner_overrun", []),
                                                 [f.at_s, end, f.extra_ms]]
        elif f.kind == "planner_error":
            onboard["inject_planner_error"] = [*onboard.get("inject_planner_error", []), [f.at_s, end]]


def process_faults(faults: tuple[FaultSpec, ...]) -> list[FaultSpec]:
    """The faults ``mavp sim`` itself carries out, in time order."""
    return sorted((f for f in faults if f.kind in PROCESS_FAULTS), key=lambda f: f.at_s)
