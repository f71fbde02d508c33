"""Link URIs: SITL versus hardware is one config string.

    udpin://127.0.0.1:14550        listen for the autopilot on UDP (ArduPilot SITL's default output)
    udpout://127.0.0.1:14555       send to an autopilot listening on UDP
    tcp://127.0.0.1:5760           connect over TCP
    serial:///dev/ttyAMA0:921600   a serial port and its baud rate (a real flight controller)
"""

from __future__ import annotations

from dataclasses import dataclass
from urllib.parse import urlparse


class LinkUriError(ValueError):
    """A link URI is malformed or names an unsupported scheme."""


@dataclass(frozen=True)
class LinkUri:
    scheme: str
    host: str = ""
    port: int = 0
    device: str = ""
    baud: int = 0

    def pymavlink_device(self) -> str:
        """The connection string ``pymavlink.mavutil.mavlink_connection`` expects."""
        if self.scheme == "serial":
            return self.device
        return f"{self.scheme}:{self.host}:{self.port}"


SCHEMES = ("udpin", "udpout", "tcp", "tcpin", "serial")


def parse_link_uri(uri: str) -> LinkUri:
    u = urlparse(uri)
    if u.scheme not in SCHEMES:
        raise LinkUriError(f"link URI {uri!r}: scheme must be one of {', '.join(SCHEMES)}")
    if u.scheme == "serial":
        path, _, baud = u.path.rpartition(":")
        if not path or not baud.isdigit():
            raise LinkUriError(f"serial URI {uri!r} must look like serial:///dev/ttyAMA0:921600")
        return LinkUri("serial", device=path, baud=int(baud))
    try:
        port = u.port
    except ValueError:
        port = None
    if not u.hostname or port is None or not 0 < port < 65536:
        raise LinkUriError(f"link URI {uri!r} must look like {u.scheme}://127.0.0.1:14550")
    return LinkUri(u.scheme, host=u.hostname, port=port)
