"""Zenoh session configuration: loopback, peer mode, no multicast scouting unless asked otherwise.

The default ``zenoh.Config()`` scouts by multicast and listens on every interface; this stack never
uses it. Tests and defaults use explicit ``tcp/127.0.0.1:<port>`` endpoints.
"""

from __future__ import annotations

import json
import socket
from collections.abc import Sequence

import zenoh


def free_tcp_port() -> int:
    """A currently free TCP port on 127.0.0.1 (bind port 0, read it, release it)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def peer_config(listen: Sequence[str] = (), connect: Sequence[str] = (), lease_ms: int = 1000) -> zenoh.Config:
    """A peer-mode config with explicit endpoints, multicast and gossip scouting off."""
    for ep in [*listen, *connect]:
        if not ep.startswith(("tcp/", "tls/", "udp/", "quic/")):
            raise ValueError(f"zenoh endpoint {ep!r} must look like tcp/127.0.0.1:7447")
    cfg = zenoh.Config()
    cfg.insert_json5("mode", json.dumps("peer"))
    cfg.insert_json5("listen/endpoints", json.dumps(list(listen)))
    cfg.insert_json5("connect/endpoints", json.dumps(list(connect)))
    cfg.insert_json5("scouting/multicast/enabled", "false")
    cfg.insert_json5("scouting/gossip/enabled", "false")
    cfg.insert_json5("transport/link/tx/lease", str(int(lease_ms)))
    return cfg
