"""Zenoh session configuration: loopback, peer mode, no multicast scouting unless asked otherwise.

The default ``zenoh.Config()`` scouts by multicast and listens on every interface; this stack never
uses it. Tests and defaults use explicit ``tcp/127.0.0.1:<port>`` endpoints.

Topology: the ground station listens on a known endpoint (``tcp/127.0.0.1:7447`` by default) and the
other processes connect to it. Zenoh peers do not route for each other, so gossip scouting stays on:
through the ground station each peer learns the others' *listen* endpoints and connects to them
directly. A process that must be reachable (the onboard process serves the goal and command
queryables) therefore also listens, on ``tcp/127.0.0.1:0`` (a free port) unless configured otherwise.
Gossip only advertises configured listen endpoints, so nothing leaves the loopback interface here.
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


def peer_config(listen: Sequence[str] = (), connect: Sequence[str] = (), lease_ms: int = 1000,
                gossip: bool = True) -> zenoh.Config:
    """A peer-mode config with explicit endpoints, multicast scouting off, gossip on (see above)."""
    for ep in [*listen, *connect]:
        if not ep.startswith(("tcp/", "tls/", "udp/", "quic/")):
            raise ValueError(f"zenoh endpoint {ep!r} must look like tcp/127.0.0.1:7447")
    cfg = zenoh.Config()
    cfg.insert_json5("mode", json.dumps("peer"))
    cfg.insert_json5("listen/endpoints", json.dumps(list(listen)))
    cfg.insert_json5("connect/endpoints", json.dumps(list(connect)))
    cfg.insert_json5("scouting/multicast/enabled", "false")
    cfg.insert_json5("scouting/gossip/enabled", "true" if gossip else "false")
    cfg.insert_json5("transport/link/tx/lease", str(int(lease_ms)))
    return cfg
