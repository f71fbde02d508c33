"""Rebuild the Foxglove scene of a logged flight: ``/scene``, ``/tf``, ``/scene/status`` and ``/log`` into an MCAP.

For logs written before the onboard loop logged its scene (or to view a flight with another beta), the
same builder as the onboard loop (:mod:`onboard.scene`) is fed from the cycle records: the estimate x
(quadrotor, payload), the plan's ``quad_enu_m`` / ``payload_enu_m``, the goal, the people's mocap poses at
the cycle time (sizes as in the review) and the vehicle's mocap attitude. Message stamps and log times are
the cycles' ``wall_unix_s``, so the file lines up with the onboard log when both are opened in Foxglove.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from mavp.flightlog import FlightLog
from mavp.review.analysis import interp_person, positions
from mavp.review.load import FlightData
from onboard.scene import (
    Person,
    SceneState,
    frame_transform,
    log_event,
    scene_entities,
    scene_status,
    scene_update,
)


def _v3(a: np.ndarray) -> tuple[float, float, float]:
    return (float(a[0]), float(a[1]), float(a[2]))


def _pts(a: np.ndarray | None) -> tuple[tuple[float, float, float], ...]:
    return () if a is None else tuple(_v3(r) for r in a)


def write_scene_log(data: FlightData, out: str | Path, rate_hz: float = 10.0) -> int:
    """Write the scene at ``rate_hz`` (of the mocap clock) into ``out``; returns the scenes written."""
    from foxglove.channels import FrameTransformChannel, SceneUpdateChannel

    c = data.cycles
    pq, pl = positions(data)
    people = {n: interp_person(data.mocap[n], c.t_s) for n in data.people}
    veh = data.mocap.get("vehicle")
    ws = data.planner.workspace
    oc = data.planner.obstacles  # the people's (mocap bodies are people)
    beta_o, beta_e = float(oc.buffer_for("person")), float(oc.expanded_for("person"))
    rq, rl = data.vehicle.quad_radius_m, data.vehicle.payload_radius_m
    written, last = 0, -math.inf
    wall = c.wall_unix_s
    with FlightLog(out, "scene") as log:
        for i in range(c.n):
            if c.t_s[i] - last < 1.0 / rate_hz - 1e-9 or not np.isfinite(wall[i]):
                continue
            last = float(c.t_s[i])
            ns = int(wall[i] * 1e9)
            q = None
            if veh is not None and veh.stamp_s.size:
                j = int(np.clip(np.searchsorted(veh.stamp_s, c.t_s[i], side="right") - 1, 0, veh.stamp_s.size - 1))
                if np.all(np.isfinite(veh.q_wxyz[j])):
                    q = tuple(float(v) for v in veh.q_wxyz[j])
            crowd = tuple(Person(n, _v3(p[i]), data.people_sizes[n]) for n, p in people.items()
                          if np.all(np.isfinite(p[i])))
            ok = np.all(np.isfinite(pq[i]))
            s = SceneState(_v3(pq[i]) if ok else None, _v3(pl[i]) if ok else None, q,  # type: ignore[arg-type]
                           crowd, _pts(c.plan_quad_enu_m[i]), _pts(c.plan_payload_enu_m[i]),
                           _v3(c.goal_enu_m[i]) if np.all(np.isfinite(c.goal_enu_m[i])) else None)
            ents = scene_entities(s, beta_o, beta_e, rq, rl, (ws.min_enu_m, ws.max_enu_m))
            log.typed_channel("/scene", SceneUpdateChannel).log(scene_update(ents, ns), log_time=ns)
            tf = frame_transform(s, ns)
            if tf is not None:
                log.typed_channel("/tf", FrameTransformChannel).log(tf, log_time=ns)
            log.record("/scene/status", scene_status(s, float(c.t_s[i]), rq, rl), log_time_ns=ns)
            written += 1
        for t, src, text in data.events:   # at the wall time of the first cycle at or after the event
            k = int(np.clip(np.searchsorted(c.t_s, t), 0, c.n - 1)) if math.isfinite(t) else 0
            if np.isfinite(wall[k]):
                log_event(log, t, src, text, stamp_ns=int(wall[k] * 1e9))
    return written
