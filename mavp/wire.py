"""The wire contract between the ground station, the onboard process and the simulator (Zenoh).

One module both sides import. Every message carries ``schema_version`` and a mocap-clock timestamp
``stamp_s`` (seconds on the motion-capture clock), has units in its field names, and is encoded as
msgpack with msgspec. :func:`decode` validates on receipt and raises :class:`WireError` (never anything
else) for a malformed payload, so receivers can count and drop it.

Key expressions live under a vehicle namespace, so several vehicles can share one ground station::

    mavp/<vehicle>/mocap/<body>     MocapPose, one per tracked body per mocap frame
"""

from __future__ import annotations

import math
import re

import msgspec

SCHEMA_VERSION = 1
ROOT = "mavp"
_NAME_RE = re.compile(r"^[A-Za-z0-9_\-]{1,64}$")


class WireError(ValueError):
    """A message could not be decoded or failed validation."""


class MocapPose(msgspec.Struct, frozen=True, tag="mocap_pose"):
    """One rigid body (or marker) seen by the motion-capture system in one frame.

    ``q_wxyz_body_to_enu`` rotates body FLU vectors into ENU, scalar first; None for a single marker
    (the payload). ``frame_seq`` is shared by all bodies of one mocap frame.
    """

    body: str
    stamp_s: float
    frame_seq: int
    pos_enu_m: tuple[float, float, float]
    q_wxyz_body_to_enu: tuple[float, float, float, float] | None = None
    schema_version: int = SCHEMA_VERSION


Message = MocapPose

_encoder = msgspec.msgpack.Encoder()
_decoder = msgspec.msgpack.Decoder(Message)


def encode(msg: Message) -> bytes:
    return _encoder.encode(msg)


def _check_finite(msg: Message) -> None:
    vals: list[float] = [msg.stamp_s, *msg.pos_enu_m]
    if isinstance(msg, MocapPose) and msg.q_wxyz_body_to_enu is not None:
        q = msg.q_wxyz_body_to_enu
        vals += list(q)
        n = math.sqrt(sum(c * c for c in q)) if all(math.isfinite(c) for c in q) else float("nan")
        if not (abs(n - 1.0) < 1e-2):
            raise WireError(f"quaternion of '{msg.body}' is not unit (norm {n})")
    if not all(math.isfinite(v) for v in vals):
        raise WireError(f"non-finite value in {type(msg).__name__} of '{msg.body}'")


def decode(payload: bytes) -> Message:
    """Decode and validate one message; raise :class:`WireError` on anything malformed."""
    try:
        msg = _decoder.decode(payload)
    except (msgspec.DecodeError, msgspec.ValidationError, TypeError, ValueError) as exc:
        raise WireError(f"malformed message: {exc}") from None
    if msg.schema_version != SCHEMA_VERSION:
        raise WireError(f"schema version {msg.schema_version}, this build speaks {SCHEMA_VERSION}")
    _check_finite(msg)
    return msg


def check_name(name: str, what: str = "name") -> str:
    if not _NAME_RE.match(name):
        raise WireError(f"{what} {name!r} must be 1-64 characters of A-Z a-z 0-9 _ -")
    return name


def mocap_key(vehicle: str, body: str = "*") -> str:
    """``mavp/<vehicle>/mocap/<body>`` (``*`` subscribes to every body)."""
    check_name(vehicle, "vehicle")
    if body != "*":
        check_name(body, "body")
    return f"{ROOT}/{vehicle}/mocap/{body}"
