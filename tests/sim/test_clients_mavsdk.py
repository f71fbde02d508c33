"""MAVSDK (the native mavsdk 4.x binding) accepts the bridge as an ArduPilot autopilot: it connects, reports
health ok and a local position, arms, takes off to 1 m, holds, lands and sees the disarm."""

from __future__ import annotations

import asyncio
import time

import pytest

mavsdk = pytest.importorskip("mavsdk.asyncio")

from mavsdk.asyncio import ComponentType, Configuration, Mavsdk  # noqa: E402
from mavsdk.asyncio.plugins.action import ActionAsync  # noqa: E402
from mavsdk.asyncio.plugins.telemetry import TelemetryAsync  # noqa: E402

from sim_bridge.demo import BridgeProcess, free_udp_port  # noqa: E402

SPEED = 2.0


async def _fly(port: int) -> dict:
    out: dict = {}
    cfg = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(cfg) as sdk:
        await sdk.add_any_connection(f"udpin://127.0.0.1:{port}")
        system = await sdk.first_autopilot(timeout_s=15)
        assert system is not None
        tel, act = TelemetryAsync(system), ActionAsync(system)
        deadline = time.monotonic() + 15
        while not await tel.health_all_ok():
            assert time.monotonic() < deadline, "health never ok"
            await asyncio.sleep(0.1)
        health = await tel.health()
        out["local_ok"] = health.is_local_position_ok and health.is_home_position_ok
        await act.set_takeoff_altitude(1.0)
        await act.arm()
        end = time.monotonic() + 5
        while not await tel.armed() and time.monotonic() < end:
            await asyncio.sleep(0.05)
        out["armed"] = await tel.armed()
        await act.takeoff()
        alts = []
        end = time.monotonic() + 6.0 / SPEED + 2.0
        while time.monotonic() < end:
            alts.append(-(await tel.position_velocity_ned()).position.down_m)
            await asyncio.sleep(0.05)
        out["max_alt"] = max(alts)
        out["hold_alt"] = alts[-1]
        await act.land()
        end = time.monotonic() + 30
        while await tel.armed():
            assert time.monotonic() < end, "never disarmed after landing"
            await asyncio.sleep(0.1)
        out["final_alt"] = -(await tel.position_velocity_ned()).position.down_m
    return out


def test_mavsdk_connects_arms_takes_off_holds_lands_and_disarms(tmp_path):
    port = free_udp_port()
    with BridgeProcess(["--mavlink", f"udpout:127.0.0.1:{port}", "--speed", str(SPEED)],
                       tmp_path / "bridge.log") as proc:
        out = asyncio.run(asyncio.wait_for(_fly(port), 90))
        log = proc.output()
    assert out["local_ok"] and out["armed"]
    assert 0.95 <= out["max_alt"] <= 1.15
    assert out["hold_alt"] == pytest.approx(1.0, abs=0.05)
    assert abs(out["final_alt"]) < 0.05
    assert "MODE GUIDED" in log and "MODE LAND" in log and "Land complete" in log
