"""Helpers of the browser tests (and of ``tools/screenshot_ground_page.py``): a ``mavp sim``-style stack whose
ground process serves the web page, and headless Debian Chromium driven by Selenium (no browser download).
"""

from __future__ import annotations

import contextlib
import shutil
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from groundstation.client import GroundClient
from mavp.sim.run import SimRun
from mavp.wire import VehicleState
from mavp.zenoh_config import free_tcp_port

CHROMIUM_FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--no-first-run", "--disable-background-networking",
                  "--disable-component-update", "--disable-sync", "--disable-quic", "--disable-dev-shm-usage",
                  "--hide-scrollbars")


def chromium_paths() -> tuple[str, str] | None:
    """(chromium, chromedriver) from Debian's packages, or None when either is not installed."""
    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    driver = shutil.which("chromedriver")
    return (browser, driver) if browser and driver else None


NO_CHROMIUM = "Debian's chromium and chromium-driver are not installed (run .ci/install-browser.sh)"


@contextlib.contextmanager
def chromium(profile_dir: Path, width: int = 1400, height: int = 980) -> Iterator[Any]:
    """A headless Chromium WebDriver with a fresh profile; quit on exit."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    paths = chromium_paths()
    if paths is None:
        raise FileNotFoundError(NO_CHROMIUM)
    opts = webdriver.ChromeOptions()
    opts.binary_location = paths[0]
    for flag in CHROMIUM_FLAGS:
        opts.add_argument(flag)
    opts.add_argument(f"--user-data-dir={profile_dir}")
    opts.add_argument(f"--window-size={width},{height}")
    driver = webdriver.Chrome(options=opts, service=Service(executable_path=paths[1]))
    try:
        yield driver
    finally:
        driver.quit()


@dataclass
class WebSimRun(SimRun):
    """:class:`mavp.sim.run.SimRun` whose ground process also serves the page on 127.0.0.1:``web_port``."""

    web_port: int = 0

    def _write_configs(self) -> dict[str, Path]:
        paths = super()._write_configs()
        if not self.web_port:
            self.web_port = free_tcp_port()
        ws = self.scenario.workspace
        ground = yaml.safe_load(paths["ground"].read_text())
        ground["web"] = {"enabled": True, "host": "127.0.0.1", "port": self.web_port,
                         "workspace_min_m": list(ws.min_m), "workspace_max_m": list(ws.max_m),
                         "view_min_m": [ws.min_m[0] - 1.0, ws.min_m[1] - 1.0, 0.0],
                         "view_max_m": [ws.max_m[0] + 1.0, ws.max_m[1] + 1.0, ws.max_m[2] + 0.4]}
        paths["ground"].write_text(yaml.safe_dump(ground, sort_keys=False))
        return paths

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.web_port}/"


def click_world(driver: Any, x_m: float, y_m: float) -> tuple[float, float]:
    """Click the top view at ENU (x, y); returns the (x, y) the page maps the intended pixel back to
    (the driver may round the element's centre: the click lands within a pixel of it)."""
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    canvas = driver.find_element(By.ID, "top")
    px, py = driver.execute_script("return window.mavp.top.toPx(arguments[0], arguments[1]);", x_m, y_m)
    w, h = driver.execute_script("const r = arguments[0].getBoundingClientRect(); return [r.width, r.height];",
                                 canvas)
    dx, dy = round(px - w / 2), round(py - h / 2)   # Selenium's offsets count from the element's centre
    ActionChains(driver).move_to_element_with_offset(canvas, dx, dy).click().perform()
    wx, wy = driver.execute_script("return window.mavp.top.toWorld(arguments[0], arguments[1]);",
                                   w / 2 + dx, h / 2 + dy)
    return float(wx), float(wy)


def state(client: GroundClient) -> VehicleState:
    """The onboard's latest VehicleState (there is one once the vehicle is up)."""
    st = client.state
    if st is None:
        raise AssertionError("no VehicleState received yet")
    return st


def goal_of(client: GroundClient) -> tuple[float, float, float]:
    goal = state(client).goal_enu_m
    if goal is None:
        raise AssertionError("the onboard side has no goal")
    return goal


def text_of(driver: Any, element_id: str) -> str:
    from selenium.webdriver.common.by import By

    return str(driver.find_element(By.ID, element_id).text)
