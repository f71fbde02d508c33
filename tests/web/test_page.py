"""End to end in headless Chromium: the ground's page against the three real processes of ``mavp sim``
(lock-step). An operator takes off, clicks a goal that the onboard side accepts and flies to, clicks one
outside the workspace and reads why it was refused, and lands — all through the page."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import pytest
import zenoh

from groundstation.client import GroundClient
from mavp.zenoh_config import peer_config
from tests.stack._stack import scenario, wait_for
from tests.web._page import (
    NO_CHROMIUM,
    WebSimRun,
    chromium,
    chromium_paths,
    click_world,
    goal_of,
    state,
    text_of,
)

pytestmark = pytest.mark.skipif(chromium_paths() is None, reason=NO_CHROMIUM)

GOAL_Z_M = 1.2
PERSON = {"name": "bob", "kind": "static", "size_m": [0.5, 0.5, 1.8], "position_m": [0.0, -1.0, 0.9]}


def verdict(driver: Any) -> str:
    return str(driver.execute_script("return document.getElementById('reply').dataset.verdict || ''"))


def side_view_rgb(driver: Any, pos_enu_m: list[float]) -> tuple[int, int, int]:
    """The side view's pixel colour at an ENU point (device pixels)."""
    return tuple(driver.execute_script("""
        const v = window.mavp.side, p = v.toPx(arguments[0][0], arguments[0][2]);
        const d = v.canvas.getContext('2d').getImageData(Math.round(p[0] * v.dpr), Math.round(p[1] * v.dpr), 1, 1);
        return [d.data[0], d.data[1], d.data[2]];""", pos_enu_m))


def test_an_operator_takes_off_sets_a_goal_by_clicking_sees_a_refusal_and_lands_through_the_page(
        tmp_path: Path) -> None:
    from selenium.webdriver.common.by import By

    sc = scenario(start_enu_m=[-1.5, 0.0, 1.0], obstacles=[PERSON])
    run = WebSimRun(sc, tmp_path / "run", seed=0, lockstep=True, quiet=True)
    run.start()
    try:
        with zenoh.open(peer_config(listen=["tcp/127.0.0.1:0"], connect=[run.hub()])) as session, \
                chromium(tmp_path / "profile") as driver:
            client = GroundClient(session, run.vehicle_ns, timeout_s=5.0, source="test")   # the test's eyes
            client.subscribe()
            wait_for(lambda: "onboard" in client.peers and client.status is not None, 120, "the onboard side", run)
            driver.get(run.url)
            wait_for(lambda: text_of(driver, "onboard").startswith("alive"), 20, "the page to see the onboard side",
                     run)
            assert text_of(driver, "conn") == "live"
            assert text_of(driver, "flight-state") == "idle"
            driver.find_element(By.ID, "goal-z").clear()
            driver.find_element(By.ID, "goal-z").send_keys(str(GOAL_Z_M))

            # take-off through the page's button (re-pressed while the onboard side refuses: not ready yet)
            def took_off() -> bool:
                if verdict(driver) in ("", "rejected", "no answer"):
                    driver.find_element(By.ID, "btn-takeoff").click()
                    wait_for(lambda: "sending" not in text_of(driver, "reply"), 10, "the take-off reply", run)
                return verdict(driver) == "accepted" and text_of(driver, "reply").startswith("takeoff")
            wait_for(took_off, 60, "an accepted take-off", run)
            wait_for(lambda: text_of(driver, "flight-state") in ("hover", "nmpc"), 60, "the hover on the page", run)

            # the page shows the vehicle where the onboard side says it is, and the person
            pos = state(client).pos_enu_m
            shown = [float(v) for v in text_of(driver, "position").strip("()").split(",")]
            assert math.dist(shown, pos) < 0.3
            r, g, b = side_view_rgb(driver, list(state(client).pos_enu_m))
            assert b > r + 60 and b > g + 40, f"no vehicle drawn at its position (rgb {r}, {g}, {b})"
            wait_for(lambda: "bob" in text_of(driver, "people"), 10, "the person on the page", run)

            # a click on the top view sets a goal that the onboard side accepts and flies to
            m_per_px = float(driver.execute_script("return window.mavp.top.mPerPx"))
            x, y = click_world(driver, 1.0, 0.5)
            # (the verdict box may still show the take-off's "accepted" until the goal's reply is in)
            wait_for(lambda: text_of(driver, "reply").startswith("goal (") and verdict(driver) == "accepted"
                     and "accepted" in text_of(driver, "reply"), 15, "the goal's verdict", run)
            wait_for(lambda: state(client).goal_enu_m is not None and goal_of(client)[0] > 0.5, 10,
                     "the onboard goal", run)
            goal = goal_of(client)
            assert math.dist(goal[:2], (x, y)) <= m_per_px and goal[2] == pytest.approx(GOAL_Z_M)
            assert math.dist(goal[:2], (1.0, 0.5)) <= 1.5 * m_per_px   # the point clicked, to the pixel
            start = math.dist(state(client).pos_enu_m, goal)
            wait_for(lambda: math.dist(state(client).pos_enu_m, goal) < 0.6 * start, 60, "progress", run)
            driver.save_screenshot(str(tmp_path / "ground-page.png"))
            wait_for(lambda: math.dist(state(client).pos_enu_m, goal) < 0.3, 60, "the vehicle at the goal", run)
            assert state(client).flight_state == "nmpc"

            # a click outside the workspace is refused, and the page says why; the goal stays
            click_world(driver, 3.6, 0.0)
            wait_for(lambda: verdict(driver) == "rejected", 15, "the refusal", run)
            assert "outside the workspace" in text_of(driver, "reply")
            assert state(client).goal_enu_m == goal

            # land
            driver.find_element(By.ID, "btn-land").click()
            wait_for(lambda: text_of(driver, "flight-state") in ("land", "landed"), 20, "landing on the page", run)
            wait_for(lambda: state(client).flight_state == "landed", 60, "the touch-down", run)
            wait_for(lambda: text_of(driver, "flight-state") == "landed", 10, "the page to show it", run)
            client.close()
    finally:
        run.stop()
    assert (tmp_path / "ground-page.png").stat().st_size > 20_000
