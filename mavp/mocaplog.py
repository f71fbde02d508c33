"""The flight-log record of a mocap pose, shared by every process that logs or replays mocap.

Topic ``/mocap/<body>`` (wire body name), JSON channel (schema ``mavp.mocap.<body>``), the fields of
:class:`mavp.wire.MocapPose` as they went on the wire (ENU, wire names)::

    {"body": "vehicle", "stamp_s": 12.345, "frame_seq": 1481, "pos_enu_m": [0.1, -0.2, 1.0],
     "q_wxyz_body_to_enu": [1.0, 0.0, 0.0, 0.0] | null, "schema_version": 1}

The record's MCAP ``log_time`` is the wall-clock receipt time (ns); ``stamp_s`` is the mocap clock.
Replay (:class:`groundstation.sources.ReplaySource`) follows ``stamp_s``. An onboard log that records the
poses it received under the same topics can be replayed the same way.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import msgspec

from mavp.flightlog import FlightLog, read_records
from mavp.wire import MocapPose, WireError, decode, encode

MOCAP_TOPIC_PREFIX = "/mocap/"


def mocap_topic(body: str) -> str:
    return MOCAP_TOPIC_PREFIX + body


def mocap_record(pose: MocapPose) -> dict[str, Any]:
    """The JSON record of one pose (no msgspec tag)."""
    return {"body": pose.body, "stamp_s": pose.stamp_s, "frame_seq": pose.frame_seq,
            "pos_enu_m": list(pose.pos_enu_m),
            "q_wxyz_body_to_enu": None if pose.q_wxyz_body_to_enu is None else list(pose.q_wxyz_body_to_enu),
            "schema_version": pose.schema_version}


def log_mocap(log: FlightLog, pose: MocapPose, log_time_ns: int | None = None) -> None:
    log.record(mocap_topic(pose.body), mocap_record(pose), log_time_ns=log_time_ns)


def pose_from_record(data: Any) -> MocapPose:
    """Inverse of :func:`mocap_record`, validated as on the wire; raises :class:`mavp.wire.WireError`."""
    if not isinstance(data, dict):
        raise WireError(f"mocap record is not a JSON object: {data!r:.80}")
    fields = {k: v for k, v in data.items() if k != "type"}
    try:
        pose = msgspec.convert(fields, MocapPose)
    except (msgspec.ValidationError, TypeError) as exc:
        raise WireError(f"malformed mocap record: {exc}") from None
    decoded = decode(encode(pose), MocapPose)
    if not isinstance(decoded, MocapPose):   # pragma: no cover - decode(expect=) already checks
        raise WireError("not a mocap pose")
    return decoded


def read_mocap(path: str | Path) -> Iterator[tuple[int, MocapPose | None]]:
    """(log_time_ns, pose) of every ``/mocap/<body>`` record in file order; pose None when malformed."""
    for rec in read_records(path):
        if not rec.topic.startswith(MOCAP_TOPIC_PREFIX):
            continue
        try:
            pose = pose_from_record(rec.data)
        except WireError:
            yield rec.log_time_ns, None
            continue
        yield rec.log_time_ns, pose
