"""MAVLink 2 signing on the bridge's links, the way ArduPilot does it once a key is set.

With a key (``--signing-key-file FILE`` or the config's ``signing_key_hex``) every link:

* signs every frame it sends (``link_id`` = the link's index, timestamp from the wall clock);
* accepts a frame only if it carries a valid signature and a timestamp newer than the last accepted one
  of its stream (link id, system, component); see :func:`onboard.link.session.strict_check_signature`.
  Unsigned frames (MAVLink 1 included), wrong signatures and replays become BAD_DATA in the parser and
  are counted as ``unsigned``, ``bad_signature`` and ``replay``; nothing of them is handled. ArduPilot
  lets an unsigned RADIO_STATUS through (a SiK radio cannot sign); so does this guard.

All links share one table of stream timestamps (as ArduPilot's ``GCS_MAVLINK`` does), so a frame
captured on one link cannot be replayed on another, and before each datagram our own timestamp is moved
up to the wall clock (ArduPilot follows its RTC), so a recording older than 60 s is refused even as a
new stream. Signing authenticates; it does not encrypt: telemetry can still be read on the network.

SETUP_SIGNING (accepted only when it passes the guard: signed with the current key, or when signing is
off) sets a new key on every link; an all-zero key turns signing off, as in ArduPilot.
"""

from __future__ import annotations

import os
from collections import Counter
from typing import Any

os.environ.setdefault("MAVLINK20", "1")

from pymavlink import mavutil

from onboard.link.session import enable_signing, signing_timestamp_now

mav: Any = mavutil.mavlink

ALLOWED_UNSIGNED = frozenset({mav.MAVLINK_MSG_ID_RADIO_STATUS})
REJECT_KINDS = ("unsigned", "bad_signature", "replay")
STATUSTEXT_PERIOD_S = 1.0


def _allow_unsigned(m: Any, msg_id: int) -> bool:
    return msg_id in ALLOWED_UNSIGNED


class SigningGuard:
    """The signing state of all of one server's links, and the count of what it refused."""

    def __init__(self, key: bytes | None) -> None:
        self.key = key
        self.streams: dict[tuple[int, int, int], int] = {}
        self.refused: Counter[str] = Counter()
        self._reported = 0
        self._last_report_wall = -1e18

    @property
    def enabled(self) -> bool:
        return self.key is not None

    def install(self, conn: Any, link_id: int) -> None:
        """Sign ``conn``'s frames with ``link_id`` and check what it receives (no-op without a key)."""
        if self.key is None:
            conn.disable_signing()
            return
        enable_signing(conn, self.key, link_id=link_id & 0xFF, allow_unsigned=_allow_unsigned)
        conn.mav.signing.stream_timestamps = self.streams

    def before_parse(self, conn: Any) -> None:
        """Keep our timestamp at least the wall clock, so old recordings fail the new-stream rule."""
        if self.key is not None:
            conn.mav.signing.timestamp = max(conn.mav.signing.timestamp, signing_timestamp_now())

    def classify(self, conn: Any, bad: Any) -> str | None:
        """The signing reason a BAD_DATA frame was refused for, counted; None if it was not signing."""
        if self.key is None or "signature" not in str(getattr(bad, "reason", "")):
            return None
        buf = bytes(bad.get_msgbuf())
        signed = len(buf) > 2 and buf[0] == mav.PROTOCOL_MARKER_V2 and buf[2] & mav.MAVLINK_IFLAG_SIGNED
        kind = (getattr(conn.mav.signing, "last_reject", "") or "bad_signature") if signed else "unsigned"
        self.refused[kind] += 1
        return kind

    def report_due(self, wall_s: float) -> str | None:
        """A STATUSTEXT line about new refusals, at most once per ``STATUSTEXT_PERIOD_S``."""
        total = sum(self.refused.values())
        if total == self._reported or wall_s - self._last_report_wall < STATUSTEXT_PERIOD_S:
            return None
        self._last_report_wall = wall_s
        new, self._reported = total - self._reported, total
        return f"Signing: refused {new} msg ({total} total)"

    def counters(self) -> dict[str, Any]:
        return {"enabled": self.enabled, **{k: int(self.refused.get(k, 0)) for k in REJECT_KINDS}}
