"""The live terminal status view of ``mavp ground`` (rich), fed by the onboard's telemetry.

:class:`StatusView` keeps the latest :class:`mavp.wire.StatusMsg`, :class:`mavp.wire.VehicleState`, the
recent :class:`mavp.wire.EventMsg` and the ground station's own health (:class:`GroundHealth`);
:meth:`StatusView.render` builds one frame (a rich renderable). ``mavp ground`` shows it with
``rich.live.Live``; tests render it into ``Console(record=True)``.
"""

from __future__ import annotations

import math
import threading
import time
from collections import deque
from dataclasses import dataclass, field

from rich.console import Group, RenderableType
from rich.panel import Panel
from rich.table import Table
from rich.text import Text

from mavp.wire import EventMsg, StatusMsg, VehicleState


@dataclass
class GroundHealth:
    """What the ground process knows about itself, refreshed by its loop."""

    vehicle: str = "mavp1"
    source_kind: str = "?"
    source_status: str = ""
    mocap_healthy: bool = False
    mocap_age_s: float = math.inf
    mocap_rate_hz: float = 0.0
    bodies: tuple[str, ...] = ()
    republished: int = 0
    malformed: int = 0
    peers: tuple[str, ...] = ()
    goal: str = "none"
    last_reply: str = ""


@dataclass
class _Stamped:
    text: str
    source: str
    wall_s: float = field(default_factory=time.time)


def _ok(flag: bool, yes: str = "ok", no: str = "LOST") -> Text:
    return Text(yes, style="bold green") if flag else Text(no, style="bold red")


def _num(v: float | None, fmt: str, unit: str = "") -> str:
    if v is None or not math.isfinite(v):
        return "-"
    return f"{v:{fmt}}{unit}"


class StatusView:
    """Latest telemetry and events; thread-safe updates from Zenoh callbacks."""

    def __init__(self, vehicle: str = "mavp1", max_events: int = 8) -> None:
        self.health = GroundHealth(vehicle=vehicle)
        self.state: VehicleState | None = None
        self.status: StatusMsg | None = None
        self.events: deque[_Stamped] = deque(maxlen=max_events)
        self._lock = threading.Lock()

    def on_state(self, msg: VehicleState) -> None:
        self.state = msg

    def on_status(self, msg: StatusMsg) -> None:
        self.status = msg

    def on_event(self, msg: EventMsg) -> None:
        with self._lock:
            self.events.append(_Stamped(msg.text, msg.source))

    def note(self, text: str, source: str = "ground") -> None:
        """A local event (shown, not published)."""
        with self._lock:
            self.events.append(_Stamped(text, source))

    def render(self) -> RenderableType:
        h, st, s = self.health, self.state, self.status
        onboard_alive = "onboard" in h.peers
        grid = Table.grid(padding=(0, 2))
        grid.add_column(style="bold cyan", no_wrap=True)
        grid.add_column()
        grid.add_column(style="bold cyan", no_wrap=True)
        grid.add_column()
        mode = st.autopilot_mode if st else "-"
        flight = (s.flight_state if s else None) or (st.flight_state if st else "-")
        armed = Text("ARMED", style="bold yellow") if st and st.armed else Text("disarmed")
        grid.add_row("mode", Text(mode), "flight state", Text(flight, style="bold"))
        grid.add_row("armed", armed, "onboard", _ok(onboard_alive, "alive", "GONE"))
        grid.add_row("link", _ok(bool(s and s.link_ok)) if s else Text("-"),
                     "latency", _num(s.latency_ms if s else None, ".1f", " ms"))
        mocap = _ok(h.mocap_healthy, "ok", "UNHEALTHY")
        grid.add_row("mocap", mocap, "source", Text(f"{h.source_kind}: {h.source_status}"))
        grid.add_row("mocap age", _num(h.mocap_age_s, ".2f", " s"), "mocap rate", _num(h.mocap_rate_hz, ".0f", " Hz"))
        grid.add_row("onboard mocap age", _num(s.mocap_age_s if s else None, ".2f", " s"),
                     "estimator", _ok(bool(st and st.estimator_healthy)) if st else Text("-"))
        grid.add_row("solve", _num(s.solve_ms if s else None, ".1f", " ms"),
                     "planner", Text(f"{s.planner_status} ({s.planner_failures} failures)" if s else "-"))
        grid.add_row("loop", _num(s.loop_ms if s else None, ".1f", " ms"),
                     "deadline misses", str(s.deadline_misses) if s else "-")
        clearance = s.nearest_clearance_m if s else None
        style = "bold red" if clearance is not None and clearance < 0.3 else ""
        grid.add_row("nearest clearance", Text(_num(clearance, ".2f", " m"), style=style),
                     "wire malformed", f"ground {h.malformed}, onboard {s.wire_malformed if s else '-'}")
        pos = st.pos_enu_m if st else None
        goal = st.goal_enu_m if st else None
        grid.add_row("position", _vec(pos), "goal (onboard)", _vec(goal))
        grid.add_row("goal program", Text(h.goal), "last reply", Text(h.last_reply))
        grid.add_row("bodies", Text(", ".join(h.bodies) or "-"), "republished", str(h.republished))
        with self._lock:
            evs = list(self.events)
        ev_table = Table(show_header=False, box=None, padding=(0, 1))
        ev_table.add_column(style="dim", no_wrap=True)
        ev_table.add_column(style="magenta", no_wrap=True)
        ev_table.add_column()
        for e in evs:
            ev_table.add_row(time.strftime("%H:%M:%S", time.localtime(e.wall_s)), e.source, e.text)
        if not evs:
            ev_table.add_row("", "", "(no events yet)")
        return Panel(Group(grid, Panel(ev_table, title="recent events", border_style="dim")),
                     title=f"mavp ground: {h.vehicle}", border_style="blue")


def _vec(v: tuple[float, ...] | None) -> str:
    return "-" if v is None else "(" + ", ".join(f"{x:+.2f}" for x in v) + ")"
