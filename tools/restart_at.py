"""The ``onboard_restart`` fault scenario with the kill moved: how far a companion that dies mid-flight lets the
payload go (SAFETY.md, "onboard process dies")::

    .venv/bin/python -m tools.restart_at 2.7 3.0 3.3 3.6 [--out DIR]

Each kill time flies the real three-process stack once (as `mavp faults` does) and prints whether the
scenario's checks are green and the payload's largest x (the end wall is at x = 3.0 m). Measured (session 28,
the kill on the period asked for: `mavp sim` holds the lock-step simulator there): 2.7 s 1.97 m; 3.0 s 3.58 m;
3.3 s (the scenario) 2.40 m; 3.4 s 2.82 m; 3.6 s 3.58 m.
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path

from mavp.sim.faultrun import fault_scenarios, fly_and_check


def fly(at_s: float, out: Path) -> str:
    ((_, sc),) = fault_scenarios(["onboard_restart"])
    data = sc.model_dump(mode="json", exclude_none=True)
    data["faults"][0]["at_s"] = at_s
    result = fly_and_check("onboard_restart", type(sc).model_validate(data), out)
    truth = json.loads((out / "onboard_restart" / "truth.json").read_text())
    x_max = max(r["payload_pos_enu_m"][0] for r in truth["trajectory"])
    failed = [c["name"] for c in result["checks"] if not c["ok"]]
    return f"killed at {at_s:.2f} s: {'green' if result['green'] else 'failed ' + ', '.join(failed)}, " \
           f"payload x max {x_max:.2f} m"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("at_s", type=float, nargs="+", help="kill times [s of simulated time]")
    ap.add_argument("--out", type=Path, default=None, help="keep the runs here (default: a temporary dir)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        root = args.out or Path(tmp)
        for at in args.at_s:
            print(fly(at, root / f"at_{at:g}"), flush=True)


if __name__ == "__main__":
    main()
