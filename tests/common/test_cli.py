"""`mavp`: a process started for one subcommand loads that one; the help lists them all. Real subprocesses."""

from __future__ import annotations

import json
import subprocess
import sys

from mavp.cli import wanted

ALL = {"bridge", "onboard", "bridge-demo", "ground", "sim", "goal", "arm", "takeoff", "hold", "resume", "land",
       "eval", "identify", "excite", "review", "soak", "faults"}


def test_the_named_subcommand_alone_is_registered_and_anything_else_registers_all():
    assert wanted(["mavp", "onboard", "--config", "x.yaml"]) == ({"onboard"}, set())
    assert wanted(["mavp", "bench", "planner", "--json", "f"]) == (set(), {"planner"})
    assert wanted(["mavp", "version"]) == (set(), set())
    for argv in (["mavp"], ["mavp", "--help"], ["mavp", "onbaord"], ["mavp", "bench"], ["mavp", "bench", "x"]):
        commands, benches = wanted(argv)
        assert commands == ALL and benches == {"stack", "planner", "estimator"}, argv


def _modules_after(argv: list[str]) -> set[str]:
    code = f"import json, sys; sys.argv = {argv!r}; import mavp.cli; print(json.dumps(sorted(sys.modules)))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True)
    return set(json.loads(out.stdout))


def test_a_ground_process_loads_neither_the_estimator_nor_the_simulator_and_help_lists_every_command():
    mods = _modules_after(["mavp", "ground", "--no-view"])
    assert "groundstation.cli" in mods
    # the estimator's bench pulled filterpy and SciPy's stats into every process, the scenario files' walkers
    # SciPy's optimize, the bridge demo pymavlink: none of them is the ground station's
    assert not {"onboard.estimation", "scipy.stats", "scipy.optimize", "sim_bridge.demo", "mavp.eval.cli"} & mods
    out = subprocess.run([sys.executable, "-m", "mavp.cli", "--help"], capture_output=True, text=True,
                         timeout=120, check=True).stdout
    listed = {line.split()[1] for line in out.splitlines() if line.startswith("│ ") and len(line.split()) > 2}
    assert ALL | {"bench", "version"} <= listed
