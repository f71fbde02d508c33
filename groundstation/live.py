"""A live Foxglove view from the ground station: the onboard scene, rebuilt from what the ground receives.

``mavp ground --foxglove-port 8765`` serves, through foxglove-sdk's WebSocket server (bound to 127.0.0.1
unless told otherwise), the same topics the onboard log carries (:mod:`onboard.scene`): ``/scene``
(SceneUpdate), ``/tf`` (world -> vehicle), ``/scene/status`` (goal distance, clearances) and ``/log``
(events), so ``configs/foxglove/mavp-layout.json`` works live and on a recorded log alike. Open Foxglove
and connect to ``ws://127.0.0.1:8765``.

Inputs are the wire messages (:mod:`mavp.wire`): :class:`VehicleState` (quadrotor, payload, goal),
:class:`PlanMsg` (predicted trajectories), :class:`MocapPose` of people (and the vehicle's attitude),
:class:`ObstacleList` (people's sizes; default 0.5 x 0.5 x 1.8 m), :class:`EventMsg`. Feed them with the
``on_*`` methods (thread-safe; Zenoh callbacks are fine), or let :meth:`LiveScene.attach` subscribe to the
vehicle's keys on a Zenoh session. A scene goes out on each VehicleState, at most ``rate_hz`` times a second.
People not seen for ``person_timeout_s`` leave the scene; a plan older than ``plan_timeout_s`` is dropped.

    live = LiveScene(port=8765)
    live.start()                      # -> the bound port
    live.attach(session, "mavp1")     # or call on_state/on_plan/on_pose/on_people/on_event yourself
    ...
    live.stop()
"""

from __future__ import annotations

import threading
import time
from collections.abc import Sequence
from typing import Any

from mavp.wire import (
    EventMsg,
    MocapPose,
    MocapSubscriber,
    ObstacleList,
    PlanMsg,
    VehicleState,
    WireError,
    key,
    sample_handler,
)
from onboard.scene import (
    BETA_E_M,
    BETA_O_M,
    DEFAULT_PERSON_SIZE_M,
    LOG_TOPIC,
    SCENE_TOPIC,
    STATUS_TOPIC,
    TF_TOPIC,
    Person,
    SceneState,
    foxglove_timestamp,
    frame_transform,
    scene_entities,
    scene_status,
    scene_update,
)


class LiveScene:
    """The ground station's Foxglove WebSocket stream of the flight scene."""

    def __init__(self, port: int = 8765, host: str = "127.0.0.1", beta_o_m: float = BETA_O_M,
                 beta_e_m: float = BETA_E_M, rate_hz: float = 10.0,
                 workspace_enu_m: tuple[Sequence[float], Sequence[float]] | None = None,
                 quad_radius_m: float = 0.15, payload_radius_m: float = 0.09,
                 person_timeout_s: float = 1.0, plan_timeout_s: float = 0.5, name: str = "mavp ground") -> None:
        self.host, self.requested_port, self.name = host, int(port), name
        self.beta_o_m, self.beta_e_m = beta_o_m, beta_e_m
        self.period_s = 1.0 / rate_hz
        self.workspace = workspace_enu_m
        self.radii = (quad_radius_m, payload_radius_m)
        self.person_timeout_s, self.plan_timeout_s = person_timeout_s, plan_timeout_s
        self._lock = threading.Lock()
        self._state: VehicleState | None = None
        self._plan: tuple[float, PlanMsg] | None = None
        self._people: dict[str, tuple[float, tuple[float, float, float]]] = {}   # name -> (rx mono, centre)
        self._sizes: dict[str, tuple[float, float, float]] = {}
        self._q: tuple[float, float, float, float] | None = None
        self._last_pub = -float("inf")
        self._server: Any = None
        self._ctx: Any = None
        self._ch: dict[str, Any] = {}
        self._subs: list[Any] = []
        self.published = 0
        self.malformed = 0
        self.last_scene: SceneState | None = None

    # --- lifecycle ------------------------------------------------------------------------------
    def start(self) -> int:
        """Start the WebSocket server (port 0: any free port); returns the bound port."""
        import foxglove
        from foxglove.channels import FrameTransformChannel, LogChannel, SceneUpdateChannel

        self._ctx = foxglove.Context()
        self._server = foxglove.start_server(name=self.name, host=self.host, port=self.requested_port,
                                             context=self._ctx)
        self._ch = {SCENE_TOPIC: SceneUpdateChannel(SCENE_TOPIC, context=self._ctx),
                    TF_TOPIC: FrameTransformChannel(TF_TOPIC, context=self._ctx),
                    LOG_TOPIC: LogChannel(LOG_TOPIC, context=self._ctx)}
        import json

        schema = foxglove.Schema(name="mavp.scene.status", encoding="jsonschema",
                                 data=json.dumps({"type": "object", "title": "mavp.scene.status"}).encode())
        self._ch[STATUS_TOPIC] = foxglove.Channel(STATUS_TOPIC, message_encoding="json", schema=schema,
                                                  context=self._ctx)
        return self.port

    @property
    def port(self) -> int:
        if self._server is None:
            raise RuntimeError("LiveScene not started")
        return int(self._server.port)

    @property
    def url(self) -> str:
        return f"ws://{self.host}:{self.port}"

    def attach(self, session: Any, vehicle: str) -> None:
        """Subscribe to the vehicle's state, plan, people, events and mocap on an open Zenoh session."""
        for topic, cls, fn in (("state", VehicleState, self.on_state), ("plan", PlanMsg, self.on_plan),
                               ("people", ObstacleList, self.on_people), ("events", EventMsg, self.on_event)):
            self._subs.append(session.declare_subscriber(key(vehicle, topic), self._decoder(cls, fn)))
        self._subs.append(MocapSubscriber(session, vehicle, callback=self.on_pose))

    def _decoder(self, cls: type, fn: Any) -> Any:
        return sample_handler(cls, fn, self._count_malformed)

    def _count_malformed(self, _exc: WireError) -> None:
        self.malformed += 1

    def stop(self) -> None:
        for sub in self._subs:
            (sub.close if isinstance(sub, MocapSubscriber) else sub.undeclare)()
        self._subs.clear()
        if self._server is not None:
            self._server.stop()
            self._server = None

    def __enter__(self) -> LiveScene:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    # --- inputs ---------------------------------------------------------------------------------
    def on_state(self, msg: VehicleState) -> None:
        with self._lock:
            self._state = msg
        now = time.monotonic()
        if now - self._last_pub >= self.period_s:
            self._last_pub = now
            self.publish()

    def on_plan(self, msg: PlanMsg) -> None:
        with self._lock:
            self._plan = (time.monotonic(), msg)

    def on_pose(self, pose: MocapPose) -> None:
        with self._lock:
            if pose.body == "vehicle":
                self._q = pose.q_wxyz_body_to_enu
            elif pose.body != "payload":
                self._people[pose.body] = (time.monotonic(), pose.pos_enu_m)

    def on_people(self, msg: ObstacleList) -> None:
        with self._lock:
            self._sizes.update({o.name: tuple(o.size_m) for o in msg.obstacles})  # type: ignore[misc]

    def on_event(self, msg: EventMsg) -> None:
        if self._server is None:
            return
        from foxglove.messages import Log, LogLevel

        ns = time.time_ns()
        self._ch[LOG_TOPIC].log(Log(timestamp=foxglove_timestamp(ns), level=LogLevel.Info, message=msg.text,
                                    name=msg.source), log_time=ns)

    # --- output ---------------------------------------------------------------------------------
    def scene_state(self) -> SceneState:
        """The scene as it stands (people seen recently, the plan if fresh)."""
        now = time.monotonic()
        with self._lock:
            st, plan, q = self._state, self._plan, self._q
            people = tuple(Person(n, tuple(c), self._sizes.get(n, DEFAULT_PERSON_SIZE_M))  # type: ignore[arg-type]
                           for n, (t, c) in sorted(self._people.items()) if now - t <= self.person_timeout_s)
        fresh = plan is not None and now - plan[0] <= self.plan_timeout_s
        return SceneState(
            quad_enu_m=None if st is None else tuple(st.pos_enu_m),  # type: ignore[arg-type]
            payload_enu_m=None if st is None else tuple(st.payload_pos_enu_m),  # type: ignore[arg-type]
            q_wxyz_body_to_enu=q, people=people,
            plan_quad_enu_m=tuple(plan[1].quad_enu_m) if fresh and plan else (),
            plan_payload_enu_m=tuple(plan[1].payload_enu_m) if fresh and plan else (),
            goal_enu_m=None if st is None or st.goal_enu_m is None else tuple(st.goal_enu_m))  # type: ignore[arg-type]

    def publish(self, stamp_ns: int | None = None) -> SceneState | None:
        """Build and send one scene now (also called by :meth:`on_state`); None when not started."""
        if self._server is None:
            return None
        import json

        s = self.scene_state()
        ns = time.time_ns() if stamp_ns is None else int(stamp_ns)
        ents = scene_entities(s, self.beta_o_m, self.beta_e_m, self.radii[0], self.radii[1], self.workspace)
        self._ch[SCENE_TOPIC].log(scene_update(ents, ns), log_time=ns)
        tf = frame_transform(s, ns)
        if tf is not None:
            self._ch[TF_TOPIC].log(tf, log_time=ns)
        t_s = None if self._state is None else self._state.stamp_s
        self._ch[STATUS_TOPIC].log(json.dumps(scene_status(s, t_s, *self.radii)).encode(), log_time=ns)
        self.last_scene = s
        self.published += 1
        return s
