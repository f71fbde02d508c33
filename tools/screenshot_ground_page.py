"""Refresh ``docs/screenshots/ground-page.png``: the ground station's browser page during a simulated flight.

Run from the repository root (needs Debian's chromium and chromium-driver: ``.ci/install-browser.sh``)::

    .venv/bin/python -m tools.screenshot_ground_page [--out docs/screenshots/ground-page.png]

It starts the three processes of ``mavp sim`` (lock-step) with the ground's page on a free 127.0.0.1 port,
takes off and sets a goal by clicking the page's top view, as an operator would, while a person walks
across; the screenshot is taken half way, with the plan's predicted trajectories on screen. Then it lands.
"""

from __future__ import annotations

import argparse
import math
import tempfile
import time
from pathlib import Path

import zenoh

from groundstation.client import GroundClient
from mavp.zenoh_config import peer_config
from tests.stack._stack import scenario, wait_for
from tests.web._page import WebSimRun, chromium, click_world, goal_of, state

START = (-1.5, 0.0, 1.2)
GOAL_XY = (1.6, 0.3)
PEOPLE = [
    {"name": "alice", "kind": "path", "size_m": [0.5, 0.5, 1.8], "waypoints_m": [[0.2, -1.2, 0.9], [0.2, 1.2, 0.9]],
     "speed_m_s": 0.3},
    {"name": "bob", "kind": "static", "size_m": [0.5, 0.5, 1.8], "position_m": [1.9, -1.0, 0.9]},
]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", type=Path, default=Path("docs/screenshots/ground-page.png"))
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="mavp-shot-") as tmp:
        sc = scenario(start_enu_m=list(START), obstacles=PEOPLE, duration_s=60.0)
        run = WebSimRun(sc, Path(tmp) / "run", seed=0, lockstep=True, quiet=True)
        run.start()
        try:
            with zenoh.open(peer_config(listen=["tcp/127.0.0.1:0"], connect=[run.hub()])) as session, \
                    chromium(Path(tmp) / "profile") as driver:
                client = GroundClient(session, run.vehicle_ns, timeout_s=5.0, source="screenshot")
                client.subscribe()
                run.take_off(client)
                driver.get(run.url)
                wait_for(lambda: driver.execute_script("return window.mavp.snapshot !== null"), 20, "the page", run)
                goal = (*click_world(driver, *GOAL_XY), 1.2)
                wait_for(lambda: state(client).goal_enu_m is not None
                         and math.dist(goal_of(client), goal) < 0.05, 20, "the clicked goal", run)
                total = math.dist(state(client).pos_enu_m, goal)
                wait_for(lambda: math.dist(state(client).pos_enu_m, goal) < 0.55 * total, 60, "half way", run)
                time.sleep(0.3)   # a snapshot or two more on the page
                args.out.parent.mkdir(parents=True, exist_ok=True)
                driver.save_screenshot(str(args.out))
                print(f"screenshot: {args.out}")
                client.send_command("land")
                wait_for(lambda: state(client).flight_state in ("land", "landed"), 20, "landing", run)
                client.close()
        finally:
            run.stop()


if __name__ == "__main__":
    main()
