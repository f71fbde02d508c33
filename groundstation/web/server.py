"""The operator's browser page of ``mavp ground`` (``--web-port 8080`` or config ``web: {enabled: true}``).

A standard-library HTTP server (:class:`http.server.ThreadingHTTPServer`) on its own thread of the ground
process, bound to a loopback address only (:class:`groundstation.config.WebConfig`). Routes::

    GET  /                 the page (static/index.html: two canvases and inline JS, no build step)
    GET  /api/snapshot     one JSON snapshot (:meth:`groundstation.web.snapshot.LiveData.snapshot`)
    GET  /api/stream       Server-Sent Events: a snapshot every 1/rate_hz s (``data: {...}``)
    POST /api/goal         {"x": m, "y": m, "z": m} (ENU) -> the onboard process's Reply as JSON
    POST /api/command      {"name": "takeoff" | "hold" | "resume" | "land" | "arm"} -> Reply as JSON

A reply is ``{"what", "accepted", "reason", "answered"}``: ``answered`` false when no onboard process
answered within the query timeout. Goals go through :meth:`GroundStation.send_goal` (logged on
``/ground/goal``, reported as an event) and commands through :meth:`GroundStation.send_command`
(``/ground/cmd``), so the page leaves the same trail as the CLI. A request that is not valid (bad JSON,
a NaN coordinate, an unknown command) is answered 400 with the reason and sends nothing.

Cross-site requests: the POST routes want ``Content-Type: application/json`` (a browser sends that
cross-origin only after a CORS preflight, which this server never grants), a ``Host`` header naming a
loopback host (no DNS rebinding) and, when the browser sends ``Origin``, the same host.
"""

from __future__ import annotations

import ipaddress
import json
import math
import socket
import threading
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib import resources
from typing import Any, Protocol
from urllib.parse import urlsplit

from groundstation.client import InvalidGoalError, NoAnswerError, check_goal
from groundstation.config import WebConfig
from groundstation.view import GroundHealth
from groundstation.web.snapshot import LiveData
from mavp.wire import COMMANDS, Reply

MAX_BODY_BYTES = 4096


class WebServerError(OSError):
    """The web server could not start (the port is taken, the address cannot be bound)."""


class Station(Protocol):
    """What the server needs of :class:`groundstation.ground.GroundStation`."""

    client: Any

    def send_goal(self, pos_enu_m: tuple[float, float, float], source: str = ...) -> Reply: ...
    def send_command(self, command: str) -> Reply: ...


def _clean(value: Any) -> Any:
    """Non-finite floats -> None, recursively (JSON has neither NaN nor inf)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_clean(v) for v in value]
    return value


def to_json(value: Any) -> bytes:
    try:
        return json.dumps(value, allow_nan=False, separators=(",", ":")).encode()
    except ValueError:
        return json.dumps(_clean(value), allow_nan=False, separators=(",", ":")).encode()


def is_loopback_name(host: str | None) -> bool:
    """``localhost`` or a loopback address (127.0.0.0/8, ::1)."""
    if not host:
        return False
    if host.lower() == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def page_html() -> bytes:
    return resources.files("groundstation.web").joinpath("static/index.html").read_bytes()


class _Server(ThreadingHTTPServer):
    daemon_threads = True
    allow_reuse_address = True
    web: GroundWeb


class _Handler(BaseHTTPRequestHandler):
    server: _Server
    server_version = "mavp-ground-web"
    protocol_version = "HTTP/1.0"   # one request per connection; the stream ends when the socket closes

    def log_message(self, format: str, *args: Any) -> None:  # the flight log and events carry what matters
        pass

    # --- helpers --------------------------------------------------------------------------------
    def _send(self, code: int, body: bytes, ctype: str = "application/json") -> None:
        self.send_response(code)
        self.send_header("Content-Type", ctype)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.send_header("X-Content-Type-Options", "nosniff")
        self.end_headers()
        self.wfile.write(body)

    def _error(self, code: int, reason: str) -> None:
        self._send(code, to_json({"accepted": False, "reason": reason, "answered": False}))

    def _host_ok(self) -> bool:
        if not is_loopback_name(urlsplit("//" + (self.headers.get("Host") or "")).hostname):
            return False
        origin = self.headers.get("Origin")
        return origin is None or origin == "null" or is_loopback_name(urlsplit(origin).hostname)

    def _json_body(self) -> dict[str, Any] | None:
        if (self.headers.get("Content-Type") or "").split(";")[0].strip().lower() != "application/json":
            self._error(HTTPStatus.UNSUPPORTED_MEDIA_TYPE, "send JSON (Content-Type: application/json)")
            return None
        try:
            n = int(self.headers.get("Content-Length") or 0)
        except ValueError:
            n = -1
        if not 0 < n <= MAX_BODY_BYTES:
            self._error(HTTPStatus.BAD_REQUEST, f"body must be 1..{MAX_BODY_BYTES} bytes of JSON")
            return None
        try:
            data = json.loads(self.rfile.read(n))
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            self._error(HTTPStatus.BAD_REQUEST, f"not JSON: {exc}")
            return None
        if not isinstance(data, dict):
            self._error(HTTPStatus.BAD_REQUEST, "body must be a JSON object")
            return None
        return data

    # --- routes ---------------------------------------------------------------------------------
    def do_GET(self) -> None:
        if not self._host_ok():
            self._error(HTTPStatus.FORBIDDEN, "the page is served to loopback hosts only")
            return
        path = urlsplit(self.path).path
        web = self.server.web
        if path in ("/", "/index.html"):
            self._send(HTTPStatus.OK, web.html, "text/html; charset=utf-8")
        elif path == "/api/snapshot":
            self._send(HTTPStatus.OK, to_json(web.data.snapshot()))
        elif path == "/api/stream":
            self._stream(web)
        elif path == "/favicon.ico":
            self._send(HTTPStatus.NO_CONTENT, b"", "image/x-icon")
        else:
            self._error(HTTPStatus.NOT_FOUND, f"no route {path}")

    def _stream(self, web: GroundWeb) -> None:
        self.send_response(HTTPStatus.OK)
        self.send_header("Content-Type", "text/event-stream")
        self.send_header("Cache-Control", "no-store")
        self.end_headers()
        period = 1.0 / web.config.rate_hz
        try:
            self.wfile.write(b"retry: 1000\n\n")
            while not web.stopping.is_set():
                self.wfile.write(b"data: " + to_json(web.data.snapshot()) + b"\n\n")
                self.wfile.flush()
                web.stopping.wait(period)
        except (BrokenPipeError, ConnectionResetError, TimeoutError, OSError):
            pass   # the page went away

    def do_POST(self) -> None:
        if not self._host_ok():
            self._error(HTTPStatus.FORBIDDEN, "the page is served to loopback hosts only")
            return
        path = urlsplit(self.path).path
        if path not in ("/api/goal", "/api/command"):
            self._error(HTTPStatus.NOT_FOUND, f"no route {path}")
            return
        data = self._json_body()
        if data is None:
            return
        web = self.server.web
        if path == "/api/goal":
            try:
                pos = check_goal([data.get("x"), data.get("y"), data.get("z")])  # type: ignore[list-item]
            except InvalidGoalError as exc:
                self._error(HTTPStatus.BAD_REQUEST, str(exc))
                return
            what = "goal (" + ", ".join(f"{v:.2f}" for v in pos) + ")"
            body = web.request(what, lambda: web.station.send_goal(pos, source="web"))
            body["goal_enu_m"] = list(pos)
        else:
            name = data.get("name")
            if name not in COMMANDS:
                self._error(HTTPStatus.BAD_REQUEST, f"unknown command {name!r}; commands: {', '.join(COMMANDS)}")
                return
            body = web.request(str(name), lambda: web.station.send_command(str(name)))
        self._send(HTTPStatus.OK, to_json(body))


class GroundWeb:
    """The page's server on a thread of the ground process; :meth:`start` returns the bound port."""

    def __init__(self, station: Station, config: WebConfig, health: GroundHealth | None = None) -> None:
        self.station = station
        self.config = config
        self.data = LiveData(station.client, config, health=(lambda: health) if health is not None else None)
        self.html = page_html()
        self.stopping = threading.Event()
        self._server: _Server | None = None
        self._thread: threading.Thread | None = None

    def start(self) -> int:
        host = self.config.host.strip("[]")
        cls = type("_Server6", (_Server,), {"address_family": socket.AF_INET6}) if ":" in host else _Server
        try:
            server = cls((host, self.config.port), _Handler)
        except OSError as exc:
            raise WebServerError(exc.errno, f"cannot serve the web page on {host}:{self.config.port}: "
                                            f"{exc.strerror or exc}") from None
        server.web = self
        self._server = server
        self.data.attach()
        self._thread = threading.Thread(target=server.serve_forever, kwargs={"poll_interval": 0.2},
                                        name="mavp-ground-web", daemon=True)
        self._thread.start()
        return self.port

    @property
    def port(self) -> int:
        if self._server is None:
            raise RuntimeError("GroundWeb not started")
        return int(self._server.server_address[1])

    @property
    def url(self) -> str:
        host = self.config.host
        host = f"[{host}]" if ":" in host and not host.startswith("[") else host
        return f"http://{host}:{self.port}/"

    def request(self, what: str, send: Any) -> dict[str, Any]:
        """Send a goal or command through the station; the verdict as JSON (also shown on every page)."""
        try:
            reply = send()
        except NoAnswerError as exc:
            return self.data.note_reply(what, False, str(exc), answered=False)
        except (ValueError, RuntimeError) as exc:   # e.g. a closing session
            return self.data.note_reply(what, False, f"not sent: {exc}", answered=False)
        return self.data.note_reply(what, bool(reply.accepted), reply.reason)

    def stop(self) -> None:
        self.stopping.set()
        if self._server is not None:
            self._server.shutdown()
            self._server.server_close()
            self._server = None
        if self._thread is not None:
            self._thread.join(timeout=2.0)
            self._thread = None
        self.data.close()

    def __enter__(self) -> GroundWeb:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()
