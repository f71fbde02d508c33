"""A running stack for tests: the three real processes of ``mavp sim`` plus an in-test ground client."""

from __future__ import annotations

import contextlib
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import zenoh

from groundstation.client import GroundClient
from mavp.sim.run import SimRun
from mavp.sim.scenario import Scenario
from mavp.zenoh_config import peer_config

BASE: dict[str, Any] = {
    "name": "stack_test", "duration_s": 40.0, "start_enu_m": [-1.5, 0.0, 1.0],
    "goal": {"kind": "none"}, "end": {"land": False},
}


def scenario(**changes: Any) -> Scenario:
    return Scenario.model_validate({**BASE, **changes})


def wait_for(cond: Callable[[], Any], timeout_s: float, what: str, run: SimRun | None = None) -> Any:
    deadline = time.monotonic() + timeout_s
    while True:
        value = cond()
        if value:
            return value
        if run is not None:
            run._check_procs()
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out after {timeout_s} s waiting for {what}")
        time.sleep(0.02)


@contextlib.contextmanager
def running_stack(tmp: Path, sc: Scenario, **kw: Any) -> Iterator[tuple[SimRun, GroundClient]]:
    run = SimRun(sc, tmp, seed=0, lockstep=True, quiet=True, **kw)
    run.start()
    try:
        with zenoh.open(peer_config(listen=["tcp/127.0.0.1:0"], connect=[run.hub()])) as session:
            client = GroundClient(session, run.vehicle_ns, timeout_s=5.0, source="test")
            client.subscribe()
            yield run, client
            client.close()
    finally:
        run.stop()


def events(client: GroundClient) -> list[str]:
    return [e.text for e in list(client.events)]
