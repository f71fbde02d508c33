"""The onboard flight state machine with its failsafes, as pure logic (no I/O, no clock of its own).

States follow the thesis' Figure 12-3 (idle -> armed -> take-off -> hover -> NMPC -> land) and add what a
lab needs: HOLD (level, zero climb, e.g. on stale mocap), PILOT (the autopilot left GUIDED: a pilot's mode
change on the RC wins, and the stack stops commanding at once), and LANDED.

Each control cycle the loop calls :meth:`FlightStateMachine.update` with what it knows (:class:`Inputs`)
and gets a :class:`Decision`: which setpoint to send (none, level-hold, or the planner's) and which
autopilot request to make (arm, take off, land). Failsafes, with defaults from :class:`FailsafeConfig`:

| trigger | default | action |
| --- | --- | --- |
| mocap stale | > 0.2 s | HOLD: the rest of the last plan (the loop), then level, zero climb, until fresh again |
| mocap stale | > 1.0 s | LAND |
| planner failing k times in a row | k = 5 | HOLD; still failing after 2 s -> LAND |
| ground link lost | > 1.0 s | finish the current goal, then hover (``on_link_loss: hover``) or land (``land``) |
| outside geofence | workspace + 0.3 m | RETURN: hover at the nearest point 0.3 m inside, then carry on |
| outside geofence, far or long | workspace + 0.6 m, or not back inside 5 s after the breach | LAND |
| autopilot leaves GUIDED/GUIDED_NOGPS | immediately | PILOT: stop the setpoint stream |
| battery low | (reported by autopilot) | LAND |
| restarted while airborne in GUIDED | at start | HOVER: hold position where it is |

After take-off the vehicle hovers at the take-off point (above where it stood, at the take-off height) until it
is slower than ``takeoff_settle_speed_m_s`` and within ``takeoff_settle_distance_m`` of it (null:
speed alone; at most ``takeoff_settle_timeout_s``) before it flies a goal: a task starts from rest, as the
thesis' do, not from the take-off's climb nor from wherever the wind drifted the climb.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum
from typing import Literal

from pydantic import Field

from mavp.schema import StrictModel


class FlightState(StrEnum):
    IDLE = "idle"
    ARMING = "arming"
    TAKEOFF = "takeoff"
    HOVER = "hover"
    NMPC = "nmpc"
    HOLD = "hold"
    RETURN = "return"      # outside the geofence: back to the nearest point inside, then HOVER
    LAND = "land"
    LANDED = "landed"
    PILOT = "pilot"


class SetpointSource(StrEnum):
    NONE = "none"          # send nothing (the autopilot flies itself, or a pilot does)
    LEVEL_HOLD = "level"   # the loop flies the rest of the last fresh plan, then level attitude, zero climb rate
    PLANNER = "planner"    # the NMPC's first input
    POSITION_HOLD = "position"  # hover at the hold point (the planner with the goal at the hold point)


class Request(StrEnum):
    NONE = "none"
    SET_GUIDED = "set_guided"
    ARM = "arm"
    TAKEOFF = "takeoff"
    LAND = "land"


class Command(StrEnum):
    """Operator commands arriving from the ground station."""

    ARM = "arm"
    TAKEOFF = "takeoff"
    HOLD = "hold"
    LAND = "land"
    RESUME = "resume"


class FailsafeConfig(StrictModel):
    mocap_hold_after_s: float = Field(0.2, gt=0, description="mocap age that triggers HOLD [s]")
    mocap_land_after_s: float = Field(1.0, gt=0, description="mocap age that triggers LAND [s]")
    planner_fail_hold_count: int = Field(5, ge=1, description="consecutive planner failures -> HOLD")
    planner_fail_land_after_s: float = Field(2.0, gt=0, description="time in planner-failure HOLD -> LAND [s]")
    link_lost_after_s: float = Field(1.0, gt=0, description="ground link silence that counts as lost [s]")
    on_link_loss: Literal["hover", "land"] = "hover"
    geofence_margin_m: float = Field(0.3, ge=0, description="distance outside the workspace that breaches the "
                                     "geofence [m]")
    geofence_action: Literal["return", "land"] = Field(
        "return", description="on a breach: return (fly back inside with the planner, avoiding everything, land "
                              "if that fails) or land where it is")
    geofence_land_margin_m: float = Field(0.6, ge=0, description="distance outside the workspace that lands at "
                                          "once, whatever the action [m]")
    geofence_return_s: float = Field(5.0, gt=0, description="not back inside the workspace this long after a "
                                     "breach -> LAND (one clock, whatever the states meanwhile) [s]")
    geofence_return_inset_m: float = Field(0.3, ge=0, description="RETURN aims this far inside the workspace [m]")
    takeoff_altitude_m: float = Field(1.0, gt=0)
    takeoff_done_tolerance_m: float = Field(0.15, gt=0)
    takeoff_settle_speed_m_s: float = Field(
        0.1, ge=0, description="after take-off the vehicle hovers at the take-off point until slower than this "
                               "before it flies a goal: a task starts from rest, as the thesis' tasks do [m/s]")
    takeoff_settle_distance_m: float | None = Field(
        0.05, gt=0, description="... and within this distance of the hover point, the take-off point at the take-off "
        "height (a wind drifts the autopilot's climb: 0.67 m/s left the vehicle 16 cm downwind; the climb overshoots: "
        "at rest at its top, 10 cm high) [m]; null: speed alone. With the "
        "bench-matched estimator (estimator: default) the hover flies back at ~6 cm/s in a wind (its velocity "
        "estimate lags the wind's drift) and waits out the timeout; with the flown one (kinematic) it settles "
        "(README, table4)")
    takeoff_settle_timeout_s: float = Field(
        3.0, ge=0, description="... but waits at most this long (0: fly the goal at once) [s]")


@dataclass(frozen=True)
class Inputs:
    t_s: float
    autopilot_mode: str          # e.g. "GUIDED", "GUIDED_NOGPS", "STABILIZE", "LAND"
    armed: bool
    landed: bool
    altitude_m: float | None     # from the estimate, None if unknown
    mocap_age_s: float           # inf if never seen
    planner_failures: int        # consecutive
    ground_link_age_s: float     # inf if never seen
    goal_reached: bool
    has_goal: bool
    outside_workspace_m: float = 0.0  # how far the estimate is outside the workspace box, 0 inside [m]
    battery_low: bool = False
    command: Command | None = None
    speed_m_s: float = 0.0            # the estimate's quadrotor speed (take-off settling) [m/s]
    hold_distance_m: float = 0.0      # the estimate's distance from where it hovers (take-off settling) [m]


@dataclass(frozen=True)
class Decision:
    state: FlightState
    setpoint: SetpointSource
    request: Request
    events: tuple[str, ...] = ()


GUIDED_MODES = ("GUIDED", "GUIDED_NOGPS")


@dataclass
class FlightStateMachine:
    config: FailsafeConfig = field(default_factory=lambda: FailsafeConfig())
    state: FlightState = FlightState.IDLE
    _entered_s: float = 0.0
    _hold_reason: str = ""
    _link_lost: bool = False
    _operator_hold: bool = False
    _takeoff_requested: bool = False
    _return_since_s: float | None = None
    _settling: bool = False           # just took off: hover until settled before flying a goal
    events_log: list[tuple[float, str]] = field(default_factory=list)

    def _go(self, t: float, new: FlightState, why: str, events: list[str]) -> None:
        if new is not self.state:
            msg = f"{self.state.value}->{new.value}: {why}"
            events.append(msg)
            self.events_log.append((t, msg))
            self.state = new
            self._entered_s = t

    def update(self, i: Inputs) -> Decision:
        ev: list[str] = []
        cfg = self.config
        s = self.state
        airborne_states = (FlightState.TAKEOFF, FlightState.HOVER, FlightState.NMPC, FlightState.HOLD,
                           FlightState.RETURN)

        # A pilot's mode change wins over everything: stop commanding.
        if s in (*airborne_states, FlightState.LAND) and i.autopilot_mode not in GUIDED_MODES \
                and not (s is FlightState.LAND and i.autopilot_mode == "LAND"):
            self._go(i.t_s, FlightState.PILOT, f"autopilot mode {i.autopilot_mode}", ev)
        if self.state is FlightState.PILOT:
            if not i.armed:
                self._go(i.t_s, FlightState.IDLE, "disarmed under pilot control", ev)
            return Decision(self.state, SetpointSource.NONE, Request.NONE, tuple(ev))

        if s is not FlightState.IDLE and s is not FlightState.ARMING and not i.armed \
                and s is not FlightState.LANDED:
            self._go(i.t_s, FlightState.LANDED if i.landed else FlightState.IDLE, "disarmed", ev)

        # Ground link bookkeeping (an event once per loss).
        lost = i.ground_link_age_s > cfg.link_lost_after_s
        if lost and not self._link_lost:
            ev.append("ground link lost")
            self.events_log.append((i.t_s, "ground link lost"))
        if not lost and self._link_lost:
            ev.append("ground link back")
            self.events_log.append((i.t_s, "ground link back"))
        self._link_lost = lost

        if self.state in airborne_states:
            out = i.outside_workspace_m
            breach = out > cfg.geofence_margin_m
            far = out > max(cfg.geofence_land_margin_m, cfg.geofence_margin_m)
            if out <= 0.0:
                self._return_since_s = None  # back inside: a later breach gets the whole geofence_return_s
            if i.battery_low:
                self._go(i.t_s, FlightState.LAND, "battery low", ev)
            elif far or (breach and (cfg.geofence_action == "land" or self.state is FlightState.TAKEOFF)):
                self._go(i.t_s, FlightState.LAND, f"geofence breached by {out:.2f} m", ev)
            elif i.mocap_age_s > cfg.mocap_land_after_s:
                self._go(i.t_s, FlightState.LAND, f"mocap stale {i.mocap_age_s:.2f} s", ev)
            elif i.command is Command.LAND:
                self._go(i.t_s, FlightState.LAND, "operator land", ev)
            elif self._return_since_s is not None and i.t_s - self._return_since_s > cfg.geofence_return_s:
                self._go(i.t_s, FlightState.LAND, f"not back inside the geofence after {cfg.geofence_return_s:g} s",
                         ev)
            elif breach and self.state in (FlightState.HOVER, FlightState.NMPC):
                if self._return_since_s is None:  # the clock runs from the first breach until back inside
                    self._return_since_s = i.t_s
                self._go(i.t_s, FlightState.RETURN, f"geofence breached by {out:.2f} m: returning inside", ev)

        s = self.state
        cmd = i.command
        if s is FlightState.IDLE:
            if i.armed and not i.landed and i.autopilot_mode in GUIDED_MODES and i.altitude_m is not None \
                    and i.altitude_m > 0.3:
                # a restarted onboard process finds the vehicle flying in GUIDED: take over, hold position
                self._go(i.t_s, FlightState.HOVER, "resumed control of an airborne vehicle", ev)
                return Decision(self.state, SetpointSource.POSITION_HOLD, Request.NONE, tuple(ev))
            if cmd in (Command.ARM, Command.TAKEOFF):
                self._go(i.t_s, FlightState.ARMING, f"operator {cmd.value}", ev)
                self._takeoff_requested = cmd is Command.TAKEOFF
                req = Request.SET_GUIDED if i.autopilot_mode not in GUIDED_MODES else Request.ARM
                return Decision(self.state, SetpointSource.NONE, req, tuple(ev))
            return Decision(s, SetpointSource.NONE, Request.NONE, tuple(ev))
        if s is FlightState.ARMING:
            if i.autopilot_mode not in GUIDED_MODES:
                return Decision(s, SetpointSource.NONE, Request.SET_GUIDED, tuple(ev))
            if not i.armed:
                if i.t_s - self._entered_s > 5.0:
                    self._go(i.t_s, FlightState.IDLE, "arming timed out", ev)
                    return Decision(self.state, SetpointSource.NONE, Request.NONE, tuple(ev))
                return Decision(s, SetpointSource.NONE, Request.ARM, tuple(ev))
            if cmd is Command.TAKEOFF or self._takeoff_requested:
                self._takeoff_requested = False
                self._go(i.t_s, FlightState.TAKEOFF, "armed, taking off", ev)
                return Decision(self.state, SetpointSource.NONE, Request.TAKEOFF, tuple(ev))
            return Decision(s, SetpointSource.NONE, Request.NONE, tuple(ev))
        if s is FlightState.LANDED:
            if cmd in (Command.ARM, Command.TAKEOFF):
                self._go(i.t_s, FlightState.ARMING, f"operator {cmd.value}", ev)
                self._takeoff_requested = cmd is Command.TAKEOFF
                return Decision(self.state, SetpointSource.NONE, Request.ARM, tuple(ev))
            return Decision(s, SetpointSource.NONE, Request.NONE, tuple(ev))
        if s is FlightState.LAND:
            if i.landed or not i.armed:
                self._go(i.t_s, FlightState.LANDED, "touched down", ev)
                return Decision(self.state, SetpointSource.NONE, Request.NONE, tuple(ev))
            req = Request.LAND if i.autopilot_mode != "LAND" else Request.NONE
            return Decision(s, SetpointSource.NONE, req, tuple(ev))
        if s is FlightState.TAKEOFF:
            alt = i.altitude_m
            if alt is not None and abs(alt - cfg.takeoff_altitude_m) < cfg.takeoff_done_tolerance_m:
                self._go(i.t_s, FlightState.HOVER, f"take-off complete at {alt:.2f} m", ev)
                self._settling = True
            elif i.t_s - self._entered_s > 15.0:
                self._go(i.t_s, FlightState.LAND, "take-off timed out", ev)
                return Decision(self.state, SetpointSource.NONE, Request.LAND, tuple(ev))
            else:
                return Decision(s, SetpointSource.NONE, Request.NONE, tuple(ev))

        # Airborne under our control: HOVER, NMPC, HOLD.
        s = self.state
        if cmd is Command.HOLD:
            self._operator_hold = True
            if self.state is not FlightState.RETURN:  # a return finishes first, then the hold applies
                self._go(i.t_s, FlightState.HOVER, "operator hold", ev)
        elif cmd is Command.RESUME:
            self._operator_hold = False
        mocap_stale = i.mocap_age_s > cfg.mocap_hold_after_s
        planner_bad = i.planner_failures >= cfg.planner_fail_hold_count
        if mocap_stale or planner_bad:
            why = "mocap stale" if mocap_stale else f"planner failed {i.planner_failures}x"
            if self.state is not FlightState.HOLD:
                self._hold_reason = why
                self._go(i.t_s, FlightState.HOLD, why, ev)
            elif planner_bad and i.t_s - self._entered_s > cfg.planner_fail_land_after_s:
                self._go(i.t_s, FlightState.LAND, "planner still failing", ev)
                return Decision(self.state, SetpointSource.NONE, Request.LAND, tuple(ev))
            return Decision(self.state, SetpointSource.LEVEL_HOLD, Request.NONE, tuple(ev))
        if self.state is FlightState.HOLD:
            self._go(i.t_s, FlightState.HOVER, f"recovered from {self._hold_reason}", ev)
        if self.state is FlightState.RETURN:
            if i.outside_workspace_m > 0.0:  # the loop's hold point is inside: the planner flies there
                return Decision(self.state, SetpointSource.POSITION_HOLD, Request.NONE, tuple(ev))
            self._go(i.t_s, FlightState.HOVER, "back inside the geofence", ev)
        if self._link_lost and cfg.on_link_loss == "land":
            self._go(i.t_s, FlightState.LAND, "ground link lost", ev)
            return Decision(self.state, SetpointSource.NONE, Request.LAND, tuple(ev))
        near = cfg.takeoff_settle_distance_m is None or i.hold_distance_m < cfg.takeoff_settle_distance_m
        settled = i.speed_m_s < cfg.takeoff_settle_speed_m_s and near
        if self._settling and (self.state is not FlightState.HOVER or settled
                               or i.t_s - self._entered_s >= cfg.takeoff_settle_timeout_s):
            self._settling = False
        if self.state is FlightState.HOVER and i.has_goal and not i.goal_reached and not self._operator_hold \
                and not self._link_lost and not self._settling:
            self._go(i.t_s, FlightState.NMPC, "goal set", ev)
        elif self.state is FlightState.NMPC and (self._operator_hold or not i.has_goal):
            self._go(i.t_s, FlightState.HOVER, "no goal", ev)
        # With the link lost the current goal is finished (NMPC stays) and then the vehicle hovers.
        if self.state is FlightState.NMPC:
            return Decision(self.state, SetpointSource.PLANNER, Request.NONE, tuple(ev))
        return Decision(self.state, SetpointSource.POSITION_HOLD, Request.NONE, tuple(ev))
