"""``configs/planner/people.yaml`` on a recorded soak contact (``tests/eval/data/misses/soak_people_seed00``),
replayed closed-loop by ``python -m tools.avoidable_loop``.

The 30-minute soak of seed 0 among four walkers who notice the vehicle (session 31, people.yaml of then: the scout
off, the refuge on) ended in a contact: the vehicle slipped past a walker coming at it, in the middle of the room, and
its payload trailed into him. A refuge from him was being flown, and the refuge then scaled the potential field
down to a tenth wherever it was flown (``refuge.field_scale_wall_m`` null). Replayed as flown, the payload touches
again; with people.yaml as it is (the field scaled only near a side wall, where its push goes into the wall) it
keeps the thesis' 0.35 m beyond S_o."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[2]
CASE = Path(__file__).parent / "data" / "misses" / "soak_people_seed00"
PEOPLE = ROOT / "configs" / "planner" / "people.yaml"


def _flat(node: dict[str, object], prefix: str = "") -> list[str]:
    """people.yaml's keys as ``--set SECTION.KEY=VALUE`` arguments."""
    out: list[str] = []
    for key, value in node.items():
        if isinstance(value, dict):
            out += _flat(value, f"{prefix}{key}.")
        else:
            out += ["--set", f"{prefix}{key}={json.dumps(value)}"]   # JSON: a YAML value
    return out


def _replay(lookback_s: float, *sets: str) -> tuple[float, float]:
    """(least clearance to a person [cm], least distance to a person's S_o [cm]) of the replay."""
    out = subprocess.run([sys.executable, "-m", "tools.avoidable_loop", str(CASE), "--solver", "rti",
                          "--lookback-s", str(lookback_s), "--after-s", "0.5", *sets], cwd=ROOT,
                         capture_output=True, text=True, timeout=900, check=True).stdout
    m = re.search(r"least clearance ([+-][\d.]+) cm.*least distance to S_o ([+-][\d.]+) cm", out)
    assert m is not None, out
    return float(m.group(1)), float(m.group(2))


def test_people_yaml_scales_the_field_only_near_a_wall() -> None:
    people = yaml.safe_load(PEOPLE.read_text())
    assert people["refuge"]["enabled"] is True and people["refuge"]["field_scale_wall_m"] is not None


@pytest.mark.parametrize("lookback_s", [2.0, 3.0])
def test_the_soak_contact_repeats_as_flown_and_not_with_people_yaml(lookback_s: float) -> None:
    clearance, _ = _replay(lookback_s, "--set", "refuge.field_scale_wall_m=null")   # people.yaml of session 31
    assert clearance < 0.0                                                          # flown: the payload 7.7 cm in
    clearance, s_o = _replay(lookback_s, *_flat(yaml.safe_load(PEOPLE.read_text())))
    assert clearance > 0.0 and s_o >= 35.0
