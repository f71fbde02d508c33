"""The ground process's configuration (``mavp ground --config configs/ground/<name>.yaml``).

One YAML file, loaded with :func:`mavp.schema.load_yaml` into :class:`GroundConfig`::

    vehicle: mavp1                    # wire namespace mavp/<vehicle>/...
    zenoh: {listen: [], connect: [tcp/127.0.0.1:7447]}
    mocap: {kind: optitrack, hostname: mocap-server.local, connect_timeout_s: 3.0, frame_timeout_s: 0.5}
    frame: {rotation: y_up, translation_m: [0, 0, 0]}      # mocap frame -> ENU (see groundstation.frames)
    bodies: {vehicle: bebop, payload: load, rename: {helmet1: alice}, ignore: [wand]}
    obstacles: [{name: alice, kind: person, size_m: [0.5, 0.5, 1.8]}]
    goal: {kind: ellipse, semi_axes_m: [1.6, 0.4], height_m: 1.4, period_s: 8.0}
    log_path: logs/ground-{time}.mcap

Mocap kinds: ``sim`` (the simulator's raw stream on ``mavp/sim/<v>/mocap/*``), ``replay`` (the
``/mocap/<body>`` records of an MCAP flight log, :mod:`mavp.mocaplog`), and the real systems of
the ``motioncapture`` package (``vicon``, ``optitrack``, ``qualisys``, ``vrpn``, and its ``mock``).
The separate ``natnet`` and ``qtm-rt`` clients are not supported: ``optitrack`` and ``qualisys`` through
``motioncapture`` cover the same systems.

People default to 0.5 x 0.5 x 1.8 m (:data:`sim_bridge.world.PERSON_SIZE_M`; the thesis gives no size).
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Annotated, Literal

from pydantic import Field, model_validator

from mavp.schema import StrictModel
from mavp.wire import WireError, check_name

Vec3 = tuple[float, float, float]
Vec2 = tuple[float, float]
PERSON_SIZE_M: Vec3 = (0.5, 0.5, 1.8)   # the same default as sim_bridge.world.PERSON_SIZE_M
RESERVED_BODIES = frozenset({"vehicle", "payload"})
MOTIONCAPTURE_KINDS = ("vicon", "optitrack", "qualisys", "vrpn", "mock")
DEFAULT_CONNECT = "tcp/127.0.0.1:7447"


def _name(value: str, what: str) -> str:
    try:
        return check_name(value, what)
    except WireError as exc:
        raise ValueError(str(exc)) from None


class ZenohEndpoints(StrictModel):
    """Peer endpoints, ``tcp/127.0.0.1:<port>`` style (see :func:`mavp.zenoh_config.peer_config`)."""

    listen: tuple[str, ...] = ()
    connect: tuple[str, ...] = (DEFAULT_CONNECT,)


class MocapSourceConfig(StrictModel):
    """Where poses come from, and when the source counts as healthy."""

    kind: Literal["sim", "replay", "vicon", "optitrack", "qualisys", "vrpn", "mock"] = "sim"
    hostname: str = Field(default="127.0.0.1", description="motioncapture: server host[:port]")
    options: dict[str, str] = Field(default_factory=dict,
                                    description="motioncapture: extra connect options (mock: rigid_bodies)")
    connect_timeout_s: float = Field(default=3.0, gt=0, description="watchdog: connect must finish by [s]")
    frame_timeout_s: float = Field(default=0.5, gt=0, description="healthy while the last frame is younger")
    reconnect_s: float = Field(default=2.0, gt=0, description="motioncapture: retry after an error [s]")
    log_path: Path | None = Field(default=None, description="replay: the MCAP log to replay")
    speed: float = Field(default=1.0, gt=0, description="replay: real-time factor")
    loop: bool = Field(default=False, description="replay: start over at the end (stamps keep increasing)")

    @model_validator(mode="after")
    def _replay_needs_log(self) -> MocapSourceConfig:
        if self.kind == "replay" and self.log_path is None:
            raise ValueError("mocap kind 'replay' needs log_path (an MCAP flight log)")
        return self


class FrameTransformConfig(StrictModel):
    """Mocap frame -> ENU: ``p_enu = R (scale p_mocap) + translation_m`` (see :mod:`groundstation.frames`).

    ``rotation`` presets: ``identity`` (the system is set up ENU, Z up, or the simulator), ``y_up``
    (OptiTrack Motive's default Y-up: ENU = (x, -z, y)), ``ned``; ``matrix`` (rows of R_enu_mocap, a proper
    rotation) overrides the preset. ``body_axes``: ``world`` when each rigid body's local axes were defined
    parallel to the mocap world axes with the vehicle level and nose along +x (Motive's default), so the
    same axis change applies on the body side; ``flu`` when the local axes already are forward-left-up.
    """

    rotation: Literal["identity", "y_up", "ned"] = "identity"
    matrix: tuple[Vec3, Vec3, Vec3] | None = None
    translation_m: Vec3 = (0.0, 0.0, 0.0)
    scale: float = Field(default=1.0, gt=0, description="mocap length unit -> m (0.001 for mm)")
    body_axes: Literal["world", "flu"] = "world"


class BodyMap(StrictModel):
    """Which mocap body is which on the wire. Bodies other than these two keep their names (or ``rename``)."""

    vehicle: str = Field(default="vehicle", description="mocap name of the vehicle's rigid body")
    payload: str = Field(default="payload", description="mocap name of the payload marker/body")
    rename: dict[str, str] = Field(default_factory=dict, description="other mocap name -> wire name")
    ignore: tuple[str, ...] = Field(default=(), description="mocap bodies never republished")
    forward_unlisted: bool = Field(default=True,
                                   description="republish bodies not in `obstacles` (listed as people)")
    payload_orientation: bool = Field(default=False,
                                      description="keep the payload's orientation (False: a single marker)")

    @model_validator(mode="after")
    def _wire_names(self) -> BodyMap:
        for src, dst in self.rename.items():
            _name(dst, f"wire name of mocap body {src!r}")
            if dst in RESERVED_BODIES:
                raise ValueError(f"rename of {src!r} to {dst!r}: that name is reserved (set bodies.{dst})")
        if self.vehicle == self.payload:
            raise ValueError("bodies.vehicle and bodies.payload must differ")
        return self


class TrackedObstacle(StrictModel):
    """A person or obstacle the mocap tracks, as published in :class:`mavp.wire.ObstacleList`."""

    name: str = Field(description="wire name (after bodies.rename)")
    kind: Literal["person", "static", "moving"] = "person"
    size_m: Vec3 = Field(default=PERSON_SIZE_M, description="full cuboid dimensions (u, v, w) [m]")

    @model_validator(mode="after")
    def _valid(self) -> TrackedObstacle:
        _name(self.name, "obstacle name")
        if self.name in RESERVED_BODIES:
            raise ValueError(f"obstacle name {self.name!r} is reserved for the vehicle's mocap bodies")
        if not all(s > 0 and math.isfinite(s) for s in self.size_m):
            raise ValueError(f"size_m {self.size_m} must be positive")
        return self


class NoGoalProgram(StrictModel):
    kind: Literal["none"] = "none"


class PointGoalProgram(StrictModel):
    """Send one goal (re-sent every ``resend_s`` until the onboard process accepts it)."""

    kind: Literal["point"] = "point"
    point_m: Vec3
    resend_s: float = Field(default=1.0, gt=0)


class WaypointGoalProgram(StrictModel):
    """Fly a list. ``onboard`` (default): sent once as a route the onboard process flies on its own clock,
    switching legs within ``tolerance_m`` (``mavp.wire.GoalRoute``). ``onboard: false``: the ground station
    sends the next waypoint once VehicleState puts the vehicle within ``tolerance_m`` (each switch then waits
    for the link, and a lock-step simulation does not repeat)."""

    kind: Literal["waypoints"] = "waypoints"
    waypoints_m: tuple[Vec3, ...] = Field(min_length=1)
    tolerance_m: float = Field(default=0.2, gt=0)
    loop: bool = False
    resend_s: float = Field(default=1.0, gt=0)
    onboard: bool = True


class EllipseGoalProgram(StrictModel):
    """A moving goal on an ellipse (thesis VI-B.2), one goal_id, re-sent at ``rate_hz``."""

    kind: Literal["ellipse"] = "ellipse"
    center_m: Vec2 = (0.0, 0.0)
    semi_axes_m: Vec2 = (1.6, 0.4)
    height_m: float = 1.4
    period_s: float = Field(default=8.0, gt=0)
    direction: Literal["anticlockwise", "clockwise"] = "anticlockwise"
    phase_rad: float = 0.0
    rate_hz: float = Field(default=10.0, gt=0, le=100)

    @model_validator(mode="after")
    def _axes(self) -> EllipseGoalProgram:
        if not all(a > 0 for a in self.semi_axes_m):
            raise ValueError(f"semi_axes_m {self.semi_axes_m} must be positive")
        return self


GoalProgramConfig = Annotated[NoGoalProgram | PointGoalProgram | WaypointGoalProgram | EllipseGoalProgram,
                              Field(discriminator="kind")]


class WebConfig(StrictModel):
    """The operator's browser page (:mod:`groundstation.web`): ``web: {enabled: true, port: 8080}``.

    Served on the loopback interface only: the page has no authentication and can land the vehicle or send
    it anywhere, so reach it from another machine through an SSH tunnel (``ssh -L 8080:127.0.0.1:8080``).
    The view box is what the two views show; the workspace box, if given, is drawn (the onboard process
    validates goals against its own workspace: the page shows its verdict).
    """

    enabled: bool = False
    host: str = Field(default="127.0.0.1", description="loopback address to bind (127.0.0.1, ::1, localhost)")
    port: int = Field(default=8080, ge=0, le=65535, description="TCP port; 0: any free port")
    rate_hz: float = Field(default=10.0, gt=0, le=50, description="snapshots pushed to each page [Hz]")
    view_min_m: Vec3 = (-4.0, -2.5, 0.0)
    view_max_m: Vec3 = (4.0, 2.5, 3.0)
    workspace_min_m: Vec3 | None = Field(default=None, description="drawn workspace box (ENU) [m]")
    workspace_max_m: Vec3 | None = None
    goal_height_m: float = Field(default=1.2, description="initial value of the page's goal height field [m]")
    obstacle_buffer_m: float = Field(default=0.2, ge=0, description="beta_o of the drawn ellipsoids S_o [m]")

    @model_validator(mode="after")
    def _valid(self) -> WebConfig:
        import ipaddress

        host = self.host.strip("[]")
        try:
            loopback = host == "localhost" or ipaddress.ip_address(host).is_loopback
        except ValueError:
            loopback = False
        if not loopback:
            raise ValueError(f"web.host {self.host!r} is not a loopback address: the page has no "
                             "authentication (use 127.0.0.1 and an SSH tunnel)")
        if not all(a < b for a, b in zip(self.view_min_m, self.view_max_m, strict=True)):
            raise ValueError(f"web.view_min_m {self.view_min_m} must be below view_max_m {self.view_max_m}")
        if (self.workspace_min_m is None) != (self.workspace_max_m is None):
            raise ValueError("web.workspace_min_m and web.workspace_max_m go together")
        return self


class GroundConfig(StrictModel):
    """Everything ``mavp ground`` needs; every field has a default (the simulator's stream)."""

    vehicle: str = "mavp1"
    zenoh: ZenohEndpoints = Field(default_factory=ZenohEndpoints)
    mocap: MocapSourceConfig = Field(default_factory=MocapSourceConfig)
    frame: FrameTransformConfig = Field(default_factory=FrameTransformConfig)
    bodies: BodyMap = Field(default_factory=BodyMap)
    obstacles: tuple[TrackedObstacle, ...] = ()
    goal: GoalProgramConfig = Field(default_factory=NoGoalProgram)
    query_timeout_s: float = Field(default=2.0, gt=0, description="goal/cmd query timeout [s]")
    people_rate_hz: float = Field(default=1.0, gt=0, description="ObstacleList publication rate [Hz]")
    web: WebConfig = Field(default_factory=WebConfig)
    log_path: Path | None = Field(default=Path("logs/ground-{time}.mcap"),
                                  description="MCAP flight log; {time} -> YYYYmmdd-HHMMSS; null: no log")

    @model_validator(mode="after")
    def _names(self) -> GroundConfig:
        _name(self.vehicle, "vehicle")
        names = [o.name for o in self.obstacles]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ValueError(f"obstacle names must be unique; repeated: {dup}")
        return self

    def resolved_log_path(self) -> Path | None:
        if self.log_path is None:
            return None
        return Path(str(self.log_path).replace("{time}", time.strftime("%Y%m%d-%H%M%S")))
