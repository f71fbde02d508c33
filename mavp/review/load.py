"""Reading a flight for review: the onboard log (required), the ground log and the simulator's truth (optional).

``load_flight(PATH)`` takes an onboard MCAP log, or a ``mavp sim`` output directory (its ``onboard.mcap``,
``ground.mcap`` for people sizes, ``truth.json`` for a truth overlay, ``config/onboard.yaml`` for the planner
and vehicle that flew). Next to a log file, ``ground.mcap`` and ``truth.json`` in the same directory are used
too. Anything that is not one of our logs raises :class:`ReviewInputError` (exit code 2 in the CLI).

The per-cycle record ``/onboard/cycle`` (see :meth:`onboard.loop.Onboard._log_cycle`) becomes arrays over
cycles with a mocap-clock time ``t_s``; missing values are NaN (``setpoint`` None in idle, no ``plan`` when
the planner did not run, no ``estimate`` before the estimator is initialised).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from mavp.flightlog import is_mavp_log, read_records
from mavp.mocaplog import MOCAP_TOPIC_PREFIX
from onboard.model.layout import NX

DEFAULT_PERSON_SIZE_M = (0.5, 0.5, 1.8)   # SEED-NOTES: the thesis gives no size; groundstation's default


class ReviewInputError(ValueError):
    """The input is not a MAVP onboard flight log (or a ``mavp sim`` directory holding one)."""


@dataclass(frozen=True)
class ReviewInputs:
    onboard: Path
    ground: Path | None = None
    truth: Path | None = None
    onboard_config: Path | None = None


@dataclass
class Cycles:
    """``/onboard/cycle`` as arrays (n cycles that carry a mocap-clock time)."""

    t_s: np.ndarray
    wall_unix_s: np.ndarray
    state: list[str]
    setpoint_source: list[str]
    autopilot_mode: list[str]
    loop_ms: np.ndarray
    latency_ms: np.ndarray
    deadline_misses: np.ndarray
    mocap_age_s: np.ndarray
    goal_enu_m: np.ndarray            # (n, 3)
    goal_id: np.ndarray
    setpoint: np.ndarray              # (n, 3) pitch_cmd_rad, roll_cmd_rad, climb_rate_cmd_m_s
    x: np.ndarray                     # (n, 16) estimate
    healthy: np.ndarray               # bool; False without an estimate
    nis: np.ndarray
    plan_status: list[str | None]
    solve_ms: np.ndarray
    iterations: np.ndarray
    max_slack: np.ndarray
    autopilot_attitude_ned_rad: np.ndarray   # (n, 3) roll, pitch, yaw; NaN when the log lacks the field
    autopilot_vel_ned_m_s: np.ndarray        # (n, 3); NaN when the log lacks the field
    cable_length_m: np.ndarray = field(default_factory=lambda: np.zeros(0))   # the estimator's; NaN if not logged
    plan_quad_enu_m: list[np.ndarray | None] = field(default_factory=list)     # (N+1, 3) per cycle
    plan_payload_enu_m: list[np.ndarray | None] = field(default_factory=list)

    @property
    def n(self) -> int:
        return int(self.t_s.size)


@dataclass
class MocapSeries:
    body: str
    log_time_ns: np.ndarray
    stamp_s: np.ndarray
    frame_seq: np.ndarray
    pos_enu_m: np.ndarray             # (n, 3)
    q_wxyz: np.ndarray                # (n, 4), NaN for a marker


@dataclass
class FlightData:
    inputs: ReviewInputs
    process: str
    cycles: Cycles
    mocap: dict[str, MocapSeries]
    events: list[tuple[float, str, str]]          # (t_s, source, text), onboard clock
    people_sizes: dict[str, tuple[float, float, float]]
    people_size_source: str
    summary: dict[str, Any] | None
    truth: dict[str, Any] | None
    planner: Any                                  # onboard.planner.config.PlannerConfig
    vehicle: Any                                  # onboard.model.VehicleParams
    rate_hz: float
    config_source: str
    notes: list[str] = field(default_factory=list)

    @property
    def people(self) -> list[str]:
        return sorted(b for b in self.mocap if b not in ("vehicle", "payload"))


def _process_of(path: Path) -> str:
    """The writing process of a MAVP log (:func:`mavp.flightlog.is_mavp_log`), or ReviewInputError saying
    what the file is instead."""
    if not path.exists():
        raise ReviewInputError(f"{path}: no such file or directory")
    if path.is_dir():
        raise ReviewInputError(f"{path} is a directory without onboard.mcap (not a `mavp sim` output)")
    with path.open("rb") as f:
        if f.read(5) != b"\x89MCAP":
            raise ReviewInputError(f"{path} is not an MCAP file (no MCAP magic bytes): not a MAVP flight log")
    if not is_mavp_log(path):
        raise ReviewInputError(f"{path} is an MCAP file but not a MAVP flight log (no '/meta/process' record "
                               "as mavp.flightlog.FlightLog writes first)")
    for rec in read_records(path, topics={"/meta/process"}):
        return str((rec.data or {}).get("process"))
    raise ReviewInputError(f"{path}: no '/meta/process' record")  # pragma: no cover - is_mavp_log said yes


def resolve_inputs(path: str | Path) -> ReviewInputs:
    p = Path(path)
    if p.is_dir() and (p / "onboard.mcap").exists():
        d, onboard = p, p / "onboard.mcap"
    else:
        d, onboard = p.parent, p
    proc = _process_of(onboard)
    if proc != "onboard":
        raise ReviewInputError(f"{onboard} is a MAVP log of the {proc!r} process; review reads the onboard "
                               "log (onboard.mcap), which holds the control cycles")
    ground = d / "ground.mcap"
    truth = d / "truth.json"
    cfg = d / "config" / "onboard.yaml"
    return ReviewInputs(onboard, ground if ground.exists() and ground != onboard else None,
                        truth if truth.exists() else None, cfg if cfg.exists() else None)


def _f(v: Any) -> float:
    return float(v) if isinstance(v, int | float) and not isinstance(v, bool) else math.nan


def _vec(v: Any, n: int) -> list[float]:
    if isinstance(v, list | tuple) and len(v) == n:
        return [_f(c) for c in v]
    return [math.nan] * n


def _traj(v: Any) -> np.ndarray | None:
    if not isinstance(v, list) or not v:
        return None
    try:
        a = np.array([_vec(r, 3) for r in v], float)
    except TypeError:
        return None
    return a if np.all(np.isfinite(a)) else None


def parse_cycles(records: list[dict[str, Any]]) -> Cycles:
    rows = [r for r in records if isinstance(r.get("t_s"), int | float)]
    n = len(rows)
    sp = np.full((n, 3), np.nan)
    x = np.full((n, NX), np.nan)
    status: list[str | None] = []
    cols: dict[str, list[float]] = {k: [] for k in ("solve_ms", "iterations", "max_slack", "nis", "cable_length_m")}
    healthy = np.zeros(n, bool)
    plan_q: list[np.ndarray | None] = []
    plan_l: list[np.ndarray | None] = []
    for i, r in enumerate(rows):
        s = r.get("setpoint")
        if isinstance(s, dict):
            sp[i] = [_f(s.get("pitch_cmd_rad")), _f(s.get("roll_cmd_rad")), _f(s.get("climb_rate_cmd_m_s"))]
        e = r.get("estimate")
        if isinstance(e, dict):
            x[i] = _vec(e.get("x"), NX)
            healthy[i] = bool(e.get("healthy"))
        cols["nis"].append(_f(e.get("nis")) if isinstance(e, dict) else math.nan)
        cols["cable_length_m"].append(_f(e.get("cable_length_m")) if isinstance(e, dict) else math.nan)
        pl = r.get("plan")
        pl = pl if isinstance(pl, dict) else {}
        status.append(pl.get("status"))
        plan_q.append(_traj(pl.get("quad_enu_m")))
        plan_l.append(_traj(pl.get("payload_enu_m")))
        for k in ("solve_ms", "iterations", "max_slack"):
            cols[k].append(_f(pl.get(k)))

    def col(k: str) -> np.ndarray:
        return np.array([_f(r.get(k)) for r in rows], float)

    return Cycles(
        t_s=col("t_s"), wall_unix_s=col("wall_unix_s"), state=[str(r.get("state")) for r in rows],
        setpoint_source=[str(r.get("setpoint_source")) for r in rows],
        autopilot_mode=[str(r.get("autopilot_mode")) for r in rows], loop_ms=col("loop_ms"),
        latency_ms=col("latency_ms"), deadline_misses=col("deadline_misses"), mocap_age_s=col("mocap_age_s"),
        goal_enu_m=np.array([_vec(r.get("goal_enu_m"), 3) for r in rows], float).reshape(n, 3),
        goal_id=col("goal_id"), setpoint=sp, x=x, healthy=healthy, nis=np.array(cols["nis"]),
        plan_status=status, solve_ms=np.array(cols["solve_ms"]), iterations=np.array(cols["iterations"]),
        max_slack=np.array(cols["max_slack"]),
        cable_length_m=np.array(cols["cable_length_m"]),
        autopilot_attitude_ned_rad=np.array([_vec(r.get("autopilot_attitude_ned_rad"), 3) for r in rows],
                                            float).reshape(n, 3),
        autopilot_vel_ned_m_s=np.array([_vec(r.get("autopilot_vel_ned_m_s"), 3) for r in rows],
                                       float).reshape(n, 3),
        plan_quad_enu_m=plan_q, plan_payload_enu_m=plan_l)


def _mocap_series(body: str, rows: list[tuple[int, dict[str, Any]]]) -> MocapSeries:
    good = [(t, d) for t, d in rows if isinstance(d.get("stamp_s"), int | float)]
    return MocapSeries(
        body=body, log_time_ns=np.array([t for t, _ in good], np.int64),
        stamp_s=np.array([_f(d["stamp_s"]) for _, d in good]),
        frame_seq=np.array([int(d.get("frame_seq") or 0) for _, d in good], np.int64),
        pos_enu_m=np.array([_vec(d.get("pos_enu_m"), 3) for _, d in good], float).reshape(-1, 3),
        q_wxyz=np.array([_vec(d.get("q_wxyz_body_to_enu"), 4) for _, d in good], float).reshape(-1, 4))


def _people_sizes(ground: Path | None, people: list[str]) -> tuple[dict[str, tuple[float, float, float]], str]:
    sizes: dict[str, tuple[float, float, float]] = {}
    if ground is not None:
        for rec in read_records(ground, topics={"/ground/people"}):
            for o in (rec.data or {}).get("obstacles") or []:
                v = _vec(o.get("size_m"), 3)
                if all(math.isfinite(c) and c > 0 for c in v):
                    sizes[str(o.get("name"))] = (v[0], v[1], v[2])
    missing = [p for p in people if p not in sizes]
    for p in missing:
        sizes[p] = DEFAULT_PERSON_SIZE_M
    if ground is None:
        src = f"default {DEFAULT_PERSON_SIZE_M} m (no ground log)"
    elif missing:
        src = f"ground log /ground/people; default {DEFAULT_PERSON_SIZE_M} m for {', '.join(missing)}"
    else:
        src = "ground log /ground/people"
    return sizes, src


def _configs(inputs: ReviewInputs, planner: str | None, vehicle: str | None) -> tuple[Any, Any, float, str]:
    from onboard.config import load_onboard_config
    from onboard.model.params import load_vehicle
    from onboard.planner.config import load_planner_config

    if inputs.onboard_config is not None and planner is None:
        oc = load_onboard_config(inputs.onboard_config)
        pc = load_planner_config(oc.planner)
        if oc.planner_overrides:
            pc = pc.replace(**oc.planner_overrides)
        return pc, load_vehicle(vehicle or oc.vehicle), float(oc.rate_hz), str(inputs.onboard_config)
    pc = load_planner_config(planner or "default")
    return pc, load_vehicle(vehicle or "bebop2"), 1.0 / pc.dt_s, \
        f"planner {planner or 'default'}, vehicle {vehicle or 'bebop2'}, rate 1/dt_s"


def load_flight(path: str | Path, planner: str | None = None, vehicle: str | None = None,
                use_truth: bool = True) -> FlightData:
    """Everything the review needs from PATH (a log file or a ``mavp sim`` directory)."""
    inputs = resolve_inputs(path)
    if not use_truth:
        inputs = ReviewInputs(inputs.onboard, inputs.ground, None, inputs.onboard_config)
    cyc: list[dict[str, Any]] = []
    mocap_rows: dict[str, list[tuple[int, dict[str, Any]]]] = {}
    events: list[tuple[float, str, str]] = []
    summary = None
    for rec in read_records(inputs.onboard):
        d = rec.data
        if d is None:
            continue
        if rec.topic == "/onboard/cycle":
            cyc.append(d)
        elif rec.topic.startswith(MOCAP_TOPIC_PREFIX):
            mocap_rows.setdefault(rec.topic[len(MOCAP_TOPIC_PREFIX):], []).append((rec.log_time_ns, d))
        elif rec.topic == "/events":
            t = d.get("t_s", d.get("stamp_s"))
            events.append((_f(t), str(d.get("source", "")), str(d.get("text", ""))))
        elif rec.topic == "/onboard/summary":
            summary = d
    cycles = parse_cycles(cyc)
    if cycles.n == 0:
        raise ReviewInputError(f"{inputs.onboard} holds no control cycles with a time (/onboard/cycle t_s): "
                               "nothing to review")
    mocap = {b: _mocap_series(b, rows) for b, rows in mocap_rows.items()}
    people = sorted(b for b in mocap if b not in ("vehicle", "payload"))
    sizes, size_src = _people_sizes(inputs.ground, people)
    truth = json.loads(inputs.truth.read_text()) if inputs.truth is not None else None
    pc, veh, rate, src = _configs(inputs, planner, vehicle)
    notes = []
    if np.all(np.isnan(cycles.autopilot_attitude_ned_rad)):
        notes.append("the log has no autopilot-reported attitude (/onboard/cycle autopilot_attitude_ned_rad): "
                     "the attitude figure shows the command, the model's estimate and the mocap attitude")
    return FlightData(inputs, "onboard", cycles, mocap, events, sizes, size_src, summary, truth, pc, veh, rate,
                      src, notes)
