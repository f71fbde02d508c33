"""Excitation-flight data for identification: commands and measured responses per input channel.

Sources
-------
* **MCAP flight log** (the onboard process' log, or ``mavp excite``'s, which writes the same records):
  ``/onboard/cycle`` records ``{"t_s", "setpoint": {"pitch_cmd_rad", "roll_cmd_rad", "climb_rate_cmd_m_s"}
  | null, "excitation": {"channel", "run", "phase"} (optional)}`` and the mocap poses ``/mocap/<body>``
  (:mod:`mavp.mocaplog`; ``stamp_s`` on the same clock as ``t_s``). The responses come from mocap:

  - pitch, roll: the model's tilt is that of the thrust axis (article eq 3; :mod:`mavp.frames`):
    d = R(q_body_to_enu) e_z,  pitch = asin(d_x),  roll = atan2(-d_y, d_z), linearly interpolated to
    the cycle times;
  - climb rate: d/dt of the mocap height, resampled evenly at the mocap's median frame interval and
    differentiated by a Savitzky-Golay filter (quartic, window ``smooth_s``), then interpolated. The
    quartic keeps the filter's bias on a ~1 Hz climb loop small (poles of a 1 s pulse response: -0.6 %
    at 0.25 s, where a quadratic's is -7 %); its noise std is ||c|| sigma for the filter's
    coefficients c (3 mm at 120 Hz over 0.25 s: 0.018 m/s).

* **CSV** with a header: ``t_s, pitch_cmd_rad, roll_cmd_rad, climb_rate_cmd_m_s, pitch_rad, roll_rad,
  climb_rate_m_s`` and optional ``channel, run, phase`` (the excitation tag), for other sources.

Segments (estimation and validation data, report Section 6-4-1: "two runs of the same experiment")
----------------------------------------------------------------------------------------------------
With excitation tags, run k of a channel is the samples tagged ``phase == "excite"`` plus ``preroll_s``
of the hover before it (a warm-up: simulated, not scored; see :class:`~onboard.identify.fit.Segment`);
the first half of the runs estimates, the rest validates. Without tags the runs are found from the
command: an *edge* is a jump |u_k - u_(k-1)| of at least 0.4 times the largest jump, and edges less than
``gap_s`` (2 s) apart belong to one run, which spans ``preroll_s`` before its first edge to ``tail_s``
after its last (0.5 s; 2.5 s for climb, where each pulse is a run of its own). A hover trim (output
offset) is estimated over the pre-roll (see :class:`~onboard.identify.fit.Segment`).
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from scipy import signal

from mavp import frames
from mavp.flightlog import LogFormatError, read_records
from mavp.mocaplog import MOCAP_TOPIC_PREFIX
from onboard.identify.fit import IdentificationError, Segment

CHANNELS = ("pitch", "roll", "climb")
CMD_KEYS = ("pitch_cmd_rad", "roll_cmd_rad", "climb_rate_cmd_m_s")
RESP_KEYS = ("pitch_rad", "roll_rad", "climb_rate_m_s")
CSV_COLUMNS = ("t_s", *CMD_KEYS, *RESP_KEYS)
TAG_COLUMNS = ("channel", "run", "phase")
CYCLE_TOPIC = "/onboard/cycle"
SG_ORDER = 4


@dataclass(frozen=True)
class Tag:
    """What the excitation flight was doing in one cycle (``mavp excite`` writes it)."""

    channel: str | None
    run: int
    phase: str


@dataclass
class FlightData:
    """Per control cycle: time, the command u (N, 3) and the measured response y (N, 3); NaN = missing."""

    t_s: np.ndarray
    u: np.ndarray
    y: np.ndarray
    tags: list[Tag | None] = field(default_factory=list)
    source: str = ""

    def __post_init__(self) -> None:
        if not self.tags:
            self.tags = [None] * self.t_s.size

    def write_csv(self, path: str | Path) -> None:
        with Path(path).open("w", newline="") as f:
            w = csv.writer(f)
            w.writerow([*CSV_COLUMNS, *TAG_COLUMNS])
            for k in range(self.t_s.size):
                tag = self.tags[k]
                w.writerow([f"{self.t_s[k]:.6f}", *(f"{v:.9g}" for v in self.u[k]), *(f"{v:.9g}" for v in self.y[k]),
                            *(("", "", "") if tag is None else (tag.channel or "", tag.run, tag.phase))])


# --- readers -----------------------------------------------------------------------------------------
def _f(v: Any) -> float:
    return float(v) if isinstance(v, int | float) and math.isfinite(float(v)) else math.nan


def _tag(rec: dict[str, Any]) -> Tag | None:
    ex = rec.get("excitation")
    if not isinstance(ex, dict):
        return None
    ch = ex.get("channel")
    return Tag(ch if ch in CHANNELS else None, int(ex.get("run", 0) or 0), str(ex.get("phase", "")))


def climb_rate_from_height(t_s: np.ndarray, z_m: np.ndarray, smooth_s: float = 0.25) -> tuple[np.ndarray, np.ndarray]:
    """(even times, dz/dt) by a quartic Savitzky-Golay derivative over ``smooth_s`` (module doc)."""
    if t_s.size < 5:
        raise IdentificationError("too few mocap frames to differentiate the height")
    h = float(np.median(np.diff(t_s)))
    grid = np.arange(t_s[0], t_s[-1] + 0.5 * h, h)
    zg = np.interp(grid, t_s, z_m)
    win = max(SG_ORDER + 3, round(smooth_s / h) | 1)
    win = min(win, grid.size - (1 - grid.size % 2))
    return grid, signal.savgol_filter(zg, win, SG_ORDER, deriv=1, delta=h, mode="interp")


def read_mcap(path: str | Path, body: str = "vehicle", smooth_s: float = 0.25) -> FlightData:
    """Cycles and mocap responses from an MCAP flight log (module doc)."""
    cyc_t: list[float] = []
    cyc_u: list[tuple[float, float, float]] = []
    tags: list[Tag | None] = []
    m_t: list[float] = []
    m_pos: list[list[float]] = []
    m_tilt: list[tuple[float, float]] = []
    mocap_topic = MOCAP_TOPIC_PREFIX + body
    for rec in read_records(path, topics={CYCLE_TOPIC, mocap_topic}):
        d = rec.data
        if not isinstance(d, dict):
            continue
        if rec.topic == CYCLE_TOPIC:
            t = _f(d.get("t_s"))
            if not math.isfinite(t):
                continue
            sp = d.get("setpoint")
            u = tuple(_f(sp.get(k)) for k in CMD_KEYS) if isinstance(sp, dict) else (math.nan,) * 3
            cyc_t.append(t)
            cyc_u.append((u[0], u[1], u[2]))
            tags.append(_tag(d))
        else:
            q, p, t = d.get("q_wxyz_body_to_enu"), d.get("pos_enu_m"), _f(d.get("stamp_s"))
            if q is None or p is None or not math.isfinite(t):
                continue
            try:
                axis = frames.quat_to_rotmat(frames.quat_normalize(q)) @ np.array([0.0, 0.0, 1.0])
                m_tilt.append(frames.model_tilt_from_thrust_axis_enu(axis))
            except (frames.FrameError, ValueError):
                continue
            m_t.append(t)
            m_pos.append([float(v) for v in p])
    if not cyc_t:
        raise LogFormatError(f"{path}: no {CYCLE_TOPIC} records with t_s")
    if len(m_t) < 5:
        raise LogFormatError(f"{path}: no (or too few) {mocap_topic} poses with an orientation")
    order = np.argsort(m_t, kind="stable")
    mt = np.asarray(m_t)[order]
    keep = np.r_[True, np.diff(mt) > 0]
    mt, pos, tilt = mt[keep], np.asarray(m_pos)[order][keep], np.asarray(m_tilt)[order][keep]
    tc_raw = np.asarray(cyc_t)
    cidx = np.argsort(tc_raw, kind="stable")
    tc, uc, tags = tc_raw[cidx], np.asarray(cyc_u)[cidx], [tags[i] for i in cidx]
    grid, zdot = climb_rate_from_height(mt, pos[:, 2], smooth_s)
    inside = (tc >= mt[0]) & (tc <= mt[-1])
    y = np.full((tc.size, 3), math.nan)
    y[inside, 0] = np.interp(tc[inside], mt, tilt[:, 0])
    y[inside, 1] = np.interp(tc[inside], mt, tilt[:, 1])
    y[inside, 2] = np.interp(tc[inside], grid, zdot)
    return FlightData(tc, uc, y, tags, source=str(path))


def read_csv(path: str | Path) -> FlightData:
    """The CSV format of the module doc (extra columns ignored; empty cells are missing)."""
    with Path(path).open(newline="") as f:
        reader = csv.DictReader(f)
        missing = [c for c in CSV_COLUMNS if c not in (reader.fieldnames or [])]
        if missing:
            raise LogFormatError(f"{path}: CSV lacks column(s) {missing}; needs {', '.join(CSV_COLUMNS)}")
        rows = list(reader)

    def num(s: str | None) -> float:
        try:
            return float(s) if s not in (None, "") else math.nan
        except ValueError:
            return math.nan

    t = np.array([num(r["t_s"]) for r in rows])
    u = np.array([[num(r[k]) for k in CMD_KEYS] for r in rows]).reshape(-1, 3)
    y = np.array([[num(r[k]) for k in RESP_KEYS] for r in rows]).reshape(-1, 3)
    tags: list[Tag | None] = []
    for r in rows:
        ch = r.get("channel") or ""
        tags.append(Tag(ch, int(num(r.get("run")) if r.get("run") else 0), r.get("phase") or "")
                    if ch in CHANNELS else None)
    ok = np.isfinite(t)
    order = np.argsort(t[ok], kind="stable")
    idx = np.flatnonzero(ok)[order]
    return FlightData(t[idx], u[idx], y[idx], [tags[i] for i in idx], source=str(path))


def read_log(path: str | Path, body: str = "vehicle", smooth_s: float = 0.25) -> FlightData:
    """MCAP or CSV, by the file's first bytes."""
    with Path(path).open("rb") as f:
        magic = f.read(5)
    if magic == b"\x89MCAP":
        return read_mcap(path, body, smooth_s)
    return read_csv(path)


# --- segments ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ChannelData:
    channel: str
    estimation: list[Segment]
    validation: list[Segment]
    note: str = ""


def _segment(data: FlightData, ch: int, i0: int, i1: int, preroll_s: float, label: str) -> Segment | None:
    """Samples i0..i1 (inclusive), extended back by the pre-roll, offsets removed; None if unusable."""
    t = data.t_s
    start = i0
    while start > 0 and t[i0] - t[start - 1] <= preroll_s + 1e-9:
        start -= 1
    sl = slice(start, i1 + 1)
    u, y, ts = data.u[sl, ch], data.y[sl, ch], t[sl]
    ok = np.isfinite(u) & np.isfinite(y)
    if not np.all(ok):  # keep the longest stretch without gaps
        breaks = np.flatnonzero(~ok)
        edges = np.r_[-1, breaks, ok.size]
        j = int(np.argmax(np.diff(edges)))
        a, b = edges[j] + 1, edges[j + 1]
        u, y, ts = u[a:b], y[a:b], ts[a:b]
        start = start + a
    if ts.size < 8:
        return None
    warmup = int(np.count_nonzero(ts < t[i0] - 1e-9))   # the hover before the run's first excited sample
    return Segment(ts, u, y, label, score_from=warmup)


def _split(channel: str, runs: list[Segment]) -> ChannelData:
    if not runs:
        raise IdentificationError(f"no excitation of the {channel} channel found in the log")
    if len(runs) == 1:
        return ChannelData(channel, runs, runs, note="one run only: validated on the estimation run")
    n_est = (len(runs) + 1) // 2
    return ChannelData(channel, runs[:n_est], runs[n_est:])


def tagged_runs(data: FlightData, channel: str, preroll_s: float = 2.0) -> list[Segment]:
    ch = CHANNELS.index(channel)
    runs: dict[int, list[int]] = {}
    for k, tag in enumerate(data.tags):
        if tag is not None and tag.channel == channel and tag.phase == "excite":
            runs.setdefault(tag.run, []).append(k)
    out = []
    for run, idx in sorted(runs.items()):
        seg = _segment(data, ch, idx[0], idx[-1], preroll_s, f"{channel} run {run}")
        if seg is not None:
            out.append(seg)
    return out


def edge_runs(data: FlightData, channel: str, preroll_s: float = 2.0, gap_s: float = 2.0,
              tail_s: float | None = None) -> list[Segment]:
    """Runs found from the command's jumps (module doc), for logs without excitation tags."""
    ch = CHANNELS.index(channel)
    u, t = data.u[:, ch], data.t_s
    du = np.abs(np.diff(u))
    du[~np.isfinite(du)] = 0.0
    if du.size == 0 or du.max() <= 0.0:
        return []
    edges = np.flatnonzero(du >= 0.4 * du.max()) + 1
    tail = (2.5 if channel == "climb" else 0.5) if tail_s is None else tail_s
    groups: list[list[int]] = [[int(edges[0])]]
    for e in edges[1:]:
        if t[e] - t[groups[-1][-1]] < gap_s:
            groups[-1].append(int(e))
        else:
            groups.append([int(e)])
    out = []
    for n, g in enumerate(groups):
        if len(g) < 2 and channel != "climb":
            continue   # a lone jump is not a square wave
        i1 = int(min(np.searchsorted(t, t[g[-1]] + tail, side="right") - 1, t.size - 1))
        seg = _segment(data, ch, g[0], i1, preroll_s, f"{channel} run {n}")
        if seg is not None:
            out.append(seg)
    return out


def channel_data(data: FlightData, channel: str, preroll_s: float = 2.0) -> ChannelData:
    """Estimation and validation segments of one channel (tags if the log has them, else edges)."""
    has_tags = any(tag is not None for tag in data.tags)   # an excitation log: trust its tags only
    runs = tagged_runs(data, channel, preroll_s) if has_tags else edge_runs(data, channel, preroll_s)
    cd = _split(channel, runs)
    if not has_tags:
        return ChannelData(cd.channel, cd.estimation, cd.validation,
                           ("runs found from command edges; " + cd.note).rstrip("; "))
    return cd
