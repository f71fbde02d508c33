"""The tuned (AVX2/FMA) BLASFEO under HPIPM: the same plans as the bundled one, chosen per process, refused
when it cannot be had. Each flight runs in a subprocess, since a process keeps the BLASFEO it loaded."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from onboard.planner import blasfeo

FLIGHT = r"""
import json, sys
from pathlib import Path
import numpy as np
from onboard.model import default_vehicle, hover_state, step
from onboard.planner import Planner, blasfeo
from onboard.planner.config import load_planner_config
from onboard.planner.types import ObstacleEstimate

cfg = load_planner_config()
cfg = cfg.replace(obstacles={**cfg.obstacles.model_dump(), "slots": 2}, scout={"enabled": False})
veh = default_vehicle()
p = Planner(cfg, veh)
x = hover_state((-1.5, 0.1, 1.1), swing_rad=(0.08, -0.05))
size = np.array([0.5, 0.5, 1.8])
people = [ObstacleEstimate("a", np.array([0.3, 0.0, 0.9]), np.array([-0.5, 0.0, 0.0]), size),
          ObstacleEstimate("b", np.array([1.2, -0.8, 0.9]), np.array([0.0, 0.4, 0.0]), size)]
u, cost = [], []
for _ in range(25):
    r = p.solve(x, (2.0, 0.0, 1.1), people)
    u.append(r.u_traj.tolist()); cost.append(r.cost)
    x = step(x, r.u0.as_array(), cfg.dt_s, "rk4", veh)
    people = [ObstacleEstimate(o.name, o.center_enu_m + o.vel_enu_m_s * cfg.dt_s, o.vel_enu_m_s, o.size_m)
              for o in people]
maps = Path("/proc/self/maps").read_text()
print(json.dumps({"active": blasfeo.active(), "u": u, "cost": cost,
                  "tuned_mapped": "libblasfeo_haswell.so" in maps}))
"""


ACTIVATE = "import json\nfrom onboard.planner import blasfeo\nprint(json.dumps({'active': blasfeo.activate()}))"


def _fly(choice: str, cache: str | None = None, code: str = FLIGHT) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "MAVP_BLASFEO": choice}
    if cache is not None:
        env["MAVP_CACHE_DIR"] = cache
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300)


needs_tuned = pytest.mark.skipif(blasfeo.available() is None, reason="tuned BLASFEO not fetched or CPU lacks "
                                 "AVX2/FMA (./run fetches it with `mavp setup blasfeo`)")


@needs_tuned
def test_the_tuned_blasfeo_gives_the_bundled_ones_plans() -> None:
    a, b = _fly("bundled"), _fly("tuned")
    assert a.returncode == 0, a.stderr
    assert b.returncode == 0, b.stderr
    ra, rb = json.loads(a.stdout.splitlines()[-1]), json.loads(b.stdout.splitlines()[-1])
    assert ra["active"] == "bundled" and not ra["tuned_mapped"]
    assert rb["active"] == "tuned" and rb["tuned_mapped"]
    # 25 closed-loop steps past a walking person: the same inputs and costs to rounding (FMA changes the last
    # bits), so the speed-up changes no plan. The scout is off: its choice among nine starts, each an SQP whose
    # step-length test compares merits, can branch on a tie to rounding (session 29, its 4.5 s search here: one
    # start of the first search ended at cost 0.143319 with one BLASFEO, 0.143145 with the other, the others
    # agreeing to 1e-10; with the scout off, the 25 steps agree to 1e-10)
    np.testing.assert_allclose(np.array(rb["u"]), np.array(ra["u"]), atol=1e-6)
    np.testing.assert_allclose(rb["cost"], ra["cost"], rtol=1e-7)


def test_a_corrupt_cached_library_is_not_loaded(tmp_path: Path) -> None:
    # a damaged or foreign file in the cache: auto falls back to the bundled build, tuned refuses with a message
    fake = tmp_path / blasfeo.cache_path().relative_to(blasfeo.cache_path().parents[2])
    fake.parent.mkdir(parents=True)
    fake.write_bytes(b"\x7fELF not really")
    auto = _fly("auto", str(tmp_path), ACTIVATE)
    assert auto.returncode == 0, auto.stderr
    assert json.loads(auto.stdout.splitlines()[-1])["active"] == "bundled"
    tuned = _fly("tuned", str(tmp_path), ACTIVATE)
    assert tuned.returncode != 0
    assert "BlasfeoError" in tuned.stderr and "mavp setup blasfeo" in tuned.stderr


def test_a_second_different_choice_in_one_process_is_refused() -> None:
    code = ("from onboard.planner import blasfeo\n"
            "print(blasfeo.activate('bundled'))\n"
            "try:\n    blasfeo.activate('tuned')\nexcept blasfeo.BlasfeoError as e:\n    print('refused', e)\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60,
                       env={k: v for k, v in os.environ.items() if k != "MAVP_BLASFEO"})
    assert r.returncode == 0, r.stderr
    out = r.stdout.splitlines()
    assert out[0] == "bundled"
    assert out[1].startswith("refused") and "new process" in out[1]


def test_an_unknown_choice_in_the_environment_is_refused() -> None:
    r = _fly("haswell", code=ACTIVATE)
    assert r.returncode != 0
    assert "MAVP_BLASFEO='haswell'" in r.stderr
