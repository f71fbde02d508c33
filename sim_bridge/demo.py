"""The quick-start flight: start the bridge as a process, fly it with a pymavlink client, log and report.

Arm in GUIDED, take off to 1 m, hover about 5 s, land, disarm; by default in lock-step (deterministic,
faster than real time; the client advances time with MAV_CMD_USER_1 "step" commands). Writes

* ``DIR/flight.mcap``: every telemetry message received, one JSON channel per MAVLink message type
  (topic ``/mavlink/<TYPE>``, schema name ``mavlink.<TYPE>``, JSON Schema encoding), log time = the
  bridge's simulated ``time_boot_ms`` where the message has one, else the last seen;
* ``DIR/truth.json``: the bridge's ground truth (``--truth-out``);
* ``DIR/report.md``: max altitude, hover altitude error, take-off and landing times.

Run ``python -m sim_bridge.demo --out DIR`` (or ``mavp demo --out DIR``), or call :func:`run_demo`.
:class:`BridgeProcess` and :class:`MavClient` are reused by the client tests.
"""

from __future__ import annotations

import json
import math
import os
import socket
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any

import typer

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil

mav: Any = mavutil.mavlink
MODE_GUIDED = 4
MODE_LAND = 9


def free_udp_port() -> int:
    """A currently free UDP port on 127.0.0.1."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


class BridgeProcess:
    """``python -m sim_bridge ARGS`` as a child process, its output in ``log_path``; a context manager."""

    def __init__(self, args: list[str], log_path: Path) -> None:
        self.args = [sys.executable, "-m", "sim_bridge", *args]
        self.log_path = Path(log_path)
        self.proc: subprocess.Popen[bytes] | None = None

    def __enter__(self) -> BridgeProcess:
        self._log = open(self.log_path, "wb")
        env = dict(os.environ, PYTHONUNBUFFERED="1")
        self.proc = subprocess.Popen(self.args, stdout=self._log, stderr=subprocess.STDOUT, env=env)
        return self

    def stop(self, timeout_s: float = 20.0) -> int:
        """SIGTERM (the bridge then writes --truth-out), wait; kill if it hangs."""
        if self.proc is None:
            return 0
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout_s)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(5)
        return int(self.proc.returncode or 0)

    def __exit__(self, *exc: object) -> None:
        self.stop()
        self._log.close()

    def output(self) -> str:
        return self.log_path.read_text(errors="replace")


class MavClient:
    """A small pymavlink ground station that listens on ``udpin:127.0.0.1:PORT`` and records everything."""

    def __init__(self, port: int, on_message: Callable[[Any], None] | None = None) -> None:
        self.conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=255,
                                               source_component=190, dialect="ardupilotmega")
        self.on_message = on_message
        self.last: dict[str, Any] = {}
        self.statustexts: list[str] = []
        self.target = (1, 1)

    def close(self) -> None:
        self.conn.close()

    def _recv(self, timeout_s: float) -> Any:
        msg = self.conn.recv_match(blocking=True, timeout=timeout_s)
        if msg is None:
            return None
        kind = msg.get_type()
        if kind == "BAD_DATA":
            return None
        self.last[kind] = msg
        if kind == "STATUSTEXT":
            self.statustexts.append(str(msg.text))
        if self.on_message is not None:
            self.on_message(msg)
        return msg

    def wait(self, predicate: Callable[[Any], bool], timeout_s: float = 10.0) -> Any:
        """Receive until a message satisfies ``predicate``; TimeoutError otherwise."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            msg = self._recv(min(0.2, max(deadline - time.monotonic(), 0.01)))
            if msg is not None and predicate(msg):
                return msg
        raise TimeoutError("no matching MAVLink message")

    def wait_type(self, kind: str, timeout_s: float = 10.0) -> Any:
        return self.wait(lambda m: m.get_type() == kind, timeout_s)

    def connect(self, timeout_s: float = 20.0) -> Any:
        hb = self.wait(lambda m: m.get_type() == "HEARTBEAT" and m.autopilot == mav.MAV_AUTOPILOT_ARDUPILOTMEGA,
                       timeout_s)
        self.target = (hb.get_srcSystem(), hb.get_srcComponent())
        self.conn.mav.heartbeat_send(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        return hb

    def command(self, cmd: int, *params: float, timeout_s: float = 10.0) -> int:
        """COMMAND_LONG and its COMMAND_ACK result (MAV_RESULT)."""
        p = [float(x) for x in params] + [0.0] * (7 - len(params))
        self.conn.mav.command_long_send(*self.target, cmd, 0, *p)
        ack = self.wait(lambda m: m.get_type() == "COMMAND_ACK" and m.command == cmd, timeout_s)
        return int(ack.result)

    def set_mode(self, mode: int) -> int:
        return self.command(mav.MAV_CMD_DO_SET_MODE, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, mode)

    def arm(self, arm: bool = True) -> int:
        return self.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1.0 if arm else 0.0)

    def takeoff(self, alt_m: float) -> int:
        return self.command(mav.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, math.nan, 0, 0, alt_m)

    def land(self) -> int:
        return self.command(mav.MAV_CMD_NAV_LAND)

    def step(self, periods: int = 1, timeout_s: float = 30.0) -> int:
        """Lock-step: advance ``periods`` periods and wait until the bridge has done them."""
        return self.command(mav.MAV_CMD_USER_1, periods, timeout_s=timeout_s)

    def heartbeat_now(self, timeout_s: float = 5.0) -> Any:
        """Ask for a HEARTBEAT (REQUEST_MESSAGE) and return it: the current mode and armed state."""
        self.conn.mav.command_long_send(*self.target, mav.MAV_CMD_REQUEST_MESSAGE, 0,
                                        mav.MAVLINK_MSG_ID_HEARTBEAT, 0, 0, 0, 0, 0, 0)
        self.wait(lambda m: m.get_type() == "COMMAND_ACK" and m.command == mav.MAV_CMD_REQUEST_MESSAGE,
                  timeout_s)
        return self.wait(lambda m: m.get_type() == "HEARTBEAT" and m.get_srcSystem() == self.target[0],
                         timeout_s)

    @staticmethod
    def is_armed(hb: Any) -> bool:
        return bool(hb.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED)


# --- the demo flight ---------------------------------------------------------------------------------
def _fly(client: MavClient, lockstep: bool, hover_s: float, alt_m: float) -> dict[str, float]:
    """GUIDED, arm, take off, hover, land, wait for the auto-disarm; return event times [s sim]."""

    def sim_t() -> float:
        m = client.last.get("LOCAL_POSITION_NED")
        return m.time_boot_ms / 1000.0 if m is not None else 0.0

    def alt() -> float:
        m = client.last.get("LOCAL_POSITION_NED")
        return -m.z if m is not None else 0.0

    def advance(seconds: float) -> None:
        if lockstep:
            client.step(max(1, round(seconds / 0.05)))
        else:
            end = time.monotonic() + seconds
            while time.monotonic() < end:
                client._recv(0.1)

    client.connect()
    if lockstep:
        client.step(1)
    else:
        client.wait_type("LOCAL_POSITION_NED")
    if client.set_mode(MODE_GUIDED) != 0 or client.arm(True) != 0:
        raise RuntimeError("the bridge refused GUIDED or arming")
    t = {"t_arm_s": sim_t()}
    if client.takeoff(alt_m) != 0:
        raise RuntimeError("the bridge refused the take-off")
    t["t_takeoff_cmd_s"] = sim_t()
    deadline = sim_t() + 20.0
    while alt() < 0.95 * alt_m and sim_t() < deadline:
        advance(0.25)
    t["t_reached_s"] = sim_t()
    advance(hover_s)
    t["t_land_cmd_s"] = sim_t()
    if client.land() != 0:
        raise RuntimeError("the bridge refused to land")
    deadline = sim_t() + 30.0
    # in real time, poll often: the disarm's time is read off the telemetry clock when it is seen, so a
    # coarse poll (0.5 s of wall time is 2 s of simulated time at 4x speed) made the landing time jitter
    poll_s = 0.5 if lockstep else 0.05
    while sim_t() < deadline:
        advance(poll_s)
        if not MavClient.is_armed(client.heartbeat_now()):
            break
    t["t_disarmed_s"] = sim_t()
    return t


class _McapLog:
    """MCAP writer with one JSON channel per MAVLink message type."""

    def __init__(self, path: Path) -> None:
        from mcap.writer import Writer

        self._f = open(path, "wb")  # noqa: SIM115 - closed in close()
        self._w = Writer(self._f)
        self._w.start(profile="", library="mavp sim_bridge.demo")
        self._channels: dict[str, int] = {}
        self._t_ns = 0
        self.count = 0

    def write(self, msg: Any) -> None:
        kind = msg.get_type()
        data = {k: v for k, v in msg.to_dict().items() if k != "mavpackettype"}
        data = {k: (v.decode("ascii", "replace") if isinstance(v, bytes) else v) for k, v in data.items()}
        if "time_boot_ms" in data:
            self._t_ns = max(self._t_ns, int(data["time_boot_ms"]) * 1_000_000)
        if kind not in self._channels:
            schema = {"type": "object", "title": f"MAVLink {kind}",
                      "properties": {k: {"type": "string" if isinstance(v, str) else
                                         "array" if isinstance(v, list) else "number"}
                                     for k, v in data.items()}}
            sid = self._w.register_schema(name=f"mavlink.{kind}", encoding="jsonschema",
                                          data=json.dumps(schema).encode())
            self._channels[kind] = self._w.register_channel(topic=f"/mavlink/{kind}",
                                                            message_encoding="json", schema_id=sid)
        payload = json.dumps(data, allow_nan=False, default=str) if _finite(data) else json.dumps(
            {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in data.items()})
        self._w.add_message(channel_id=self._channels[kind], log_time=self._t_ns, publish_time=self._t_ns,
                            data=payload.encode(), sequence=self.count)
        self.count += 1

    def close(self) -> None:
        self._w.finish()
        self._f.close()


def _finite(d: dict[str, Any]) -> bool:
    return all(math.isfinite(v) for v in d.values() if isinstance(v, float))


def run_demo(out_dir: str | Path, lockstep: bool = True, speed: float = 4.0, hover_s: float = 5.0,
             alt_m: float = 1.0, seed: int = 0) -> dict[str, Any]:
    """Fly the demo; write ``flight.mcap``, ``truth.json``, ``bridge.log`` and ``report.md`` to
    ``out_dir``; return the figures of the report."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    port = free_udp_port()
    args = ["--mavlink", f"udpout:127.0.0.1:{port}", "--seed", str(seed), "--truth-out",
            str(out / "truth.json")]
    args += ["--lockstep"] if lockstep else ["--speed", str(speed)]
    samples: list[tuple[float, float]] = []   # (sim t, altitude) from LOCAL_POSITION_NED
    log = _McapLog(out / "flight.mcap")

    def record(msg: Any) -> None:
        log.write(msg)
        if msg.get_type() == "LOCAL_POSITION_NED":
            samples.append((msg.time_boot_ms / 1000.0, -float(msg.z)))

    wall0 = time.monotonic()
    client = MavClient(port, record)
    try:
        with BridgeProcess(args, out / "bridge.log") as proc:
            times = _fly(client, lockstep, hover_s, alt_m)
            proc.stop()
    finally:
        client.close()
        log.close()
    wall_s = time.monotonic() - wall0
    hover = [a for t, a in samples if times["t_reached_s"] + 1.0 <= t <= times["t_land_cmd_s"]]
    figures: dict[str, Any] = {
        "clock": "lock-step" if lockstep else f"real time x{speed:g}",
        "max_altitude_m": max((a for _, a in samples), default=float("nan")),
        "hover_samples": len(hover),
        "hover_mean_alt_error_m": (sum(hover) / len(hover) - alt_m) if hover else float("nan"),
        "hover_max_abs_alt_error_m": max((abs(a - alt_m) for a in hover), default=float("nan")),
        "takeoff_time_s": times["t_reached_s"] - times["t_takeoff_cmd_s"],
        "landing_time_s": times["t_disarmed_s"] - times["t_land_cmd_s"],
        "disarmed_after_landing": times["t_disarmed_s"] < times["t_land_cmd_s"] + 30.0,
        "final_altitude_m": samples[-1][1] if samples else float("nan"),
        "sim_time_s": times["t_disarmed_s"],
        "wall_time_s": wall_s,
        "messages_logged": log.count,
        **times,
    }
    truth_path = out / "truth.json"
    if truth_path.exists():
        truth = json.loads(truth_path.read_text())
        figures["truth_max_altitude_m"] = max(p["pos_enu_m"][2] for p in truth["trajectory"])
    _write_report(out / "report.md", figures, alt_m, hover_s)
    return figures


def _write_report(path: Path, f: dict[str, Any], alt_m: float, hover_s: float) -> None:
    lines = [
        "# MAVP demo flight (simulated)", "",
        f"GUIDED, arm, NAV_TAKEOFF to {alt_m:.2f} m, hover {hover_s:.1f} s, NAV_LAND, auto-disarm. "
        f"Clock: {f['clock']}; {f['sim_time_s']:.2f} s simulated in {f['wall_time_s']:.2f} s wall time.", "",
        "| figure | value |", "| --- | --- |",
        f"| max altitude (telemetry) | {f['max_altitude_m']:.3f} m |",
        f"| max altitude (ground truth) | {f.get('truth_max_altitude_m', float('nan')):.3f} m |",
        f"| take-off time to 95 % of {alt_m:.2f} m | {f['takeoff_time_s']:.2f} s |",
        f"| hover mean altitude error | {f['hover_mean_alt_error_m']:+.4f} m ({f['hover_samples']} samples) |",
        f"| hover max abs altitude error | {f['hover_max_abs_alt_error_m']:.4f} m |",
        f"| landing time (NAV_LAND to disarmed) | {f['landing_time_s']:.2f} s |",
        f"| final altitude | {f['final_altitude_m']:.3f} m |",
        f"| telemetry messages logged | {f['messages_logged']} (flight.mcap) |", "",
        "Hover statistics use the LOCAL_POSITION_NED samples from 1 s after reaching 95 % of the target "
        "until the land command.", "",
    ]
    path.write_text("\n".join(lines))


def demo(
    out: Annotated[Path, typer.Option("--out", "-o", help="Output directory for the log and report.")]
    = Path("demo_out"),
    lockstep: Annotated[bool, typer.Option("--lockstep/--realtime", help="Clock of the bridge.")] = True,
    speed: Annotated[float, typer.Option("--speed", help="Real-time factor with --realtime.")] = 4.0,
    hover: Annotated[float, typer.Option("--hover", help="Hover time [s].")] = 5.0,
    seed: Annotated[int, typer.Option("--seed")] = 0,
) -> None:
    """Quick-start flight: bridge + pymavlink client; arm, take off to 1 m, hover, land; MCAP log + report."""
    figures = run_demo(out, lockstep=lockstep, speed=speed, hover_s=hover, seed=seed)
    typer.echo((out / "report.md").read_text())
    typer.echo(json.dumps({k: v for k, v in figures.items() if isinstance(v, int | float | str | bool)},
                          indent=1))


if __name__ == "__main__":
    typer.run(demo)
