"""How much a flight log's writer grows the process while it writes (SAFETY.md, "Soak": memory).

Writes what the onboard process logs in 30 simulated minutes of the soak (36 000 control-cycle records at
20 Hz and 36 mocap poses per cycle: six bodies at 120 Hz) through :class:`mavp.flightlog.FlightLog`, and
prints the resident memory after a warm-up and at the end, for each chunk size asked::

    .venv/bin/python -m tools.log_memory [--cycles 36000] [--chunk-kib 32 --chunk-kib 1024]

Measured (session 5): +1.96 MB with the log's 32 KiB chunks, +0.00 MB with 1 MiB chunks (the MCAP writer
keeps one chunk index per chunk for the summary it writes at close). These records are smaller than the
soak's (more chunks for those): with a cycle record taken from a soak log, +4.6 MB against -1.6 MB.
"""

from __future__ import annotations

import argparse
import os
import tempfile
from pathlib import Path

from mavp.flightlog import FlightLog
from mavp.sim.soak import rss_mb


def _rss_mb() -> float:
    mb = rss_mb(os.getpid())
    assert mb is not None
    return mb


def _cycle(k: int) -> dict[str, object]:
    """A control-cycle record shaped like the onboard's /onboard/cycle (sizes, not values, matter here)."""
    return {"t_s": k * 0.05, "state": "nmpc", "setpoint_source": "planner", "autopilot_mode": "GUIDED",
            "loop_ms": 5.0, "latency_ms": 15.0, "deadline_misses": 0, "goal_enu_m": [1.0, 0.5, 1.2],
            "setpoint": {"pitch_cmd_rad": 0.1, "roll_cmd_rad": -0.1, "climb_rate_cmd_m_s": 0.0},
            "estimate": {"x": [0.01 * i for i in range(16)], "cov_diag": [1e-4] * 16, "healthy": True},
            "plan": {"status": "ITERATE", "solve_ms": 3.0, "max_slack": 0.0, "cost": 1.0,
                     "quad_enu_m": [[0.1 * i, 0.0, 1.2] for i in range(19)],
                     "payload_enu_m": [[0.1 * i, 0.0, 0.43] for i in range(19)],
                     "obstacles_used": ["person1", "person2", "person3", "person4"]}}


def measure(cycles: int, chunk_kib: int, out: Path) -> tuple[float, float]:
    """(RSS after 1/18 of the cycles, RSS at the end) [MB] while writing the log into ``out``."""
    warm = 0.0
    with FlightLog(out, "onboard", chunk_size=chunk_kib * 1024) as log:
        for k in range(cycles):
            ns = int(k * 5e7)
            log.record("/onboard/cycle", _cycle(k), log_time_ns=ns)
            for body in range(6):
                for j in range(6):
                    log.record(f"/mocap/body{body}", {"body": f"body{body}", "stamp_s": k * 0.05 + j / 120.0,
                                                      "frame_seq": 6 * k + j, "pos_enu_m": [0.1, 0.2, 0.3],
                                                      "q_wxyz_body_to_enu": [1.0, 0.0, 0.0, 0.0]},
                               log_time_ns=ns + j * 8_000_000)
            if k == cycles // 18:
                warm = _rss_mb()
        end = _rss_mb()
    return warm, end


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cycles", type=int, default=36_000)
    ap.add_argument("--chunk-kib", type=int, action="append", help="chunk sizes to try [KiB] (default 32, 1024)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        for kib in args.chunk_kib or [32, 1024]:
            warm, end = measure(args.cycles, kib, Path(tmp) / f"log_{kib}.mcap")
            print(f"chunk {kib:5d} KiB: RSS {warm:.1f} -> {end:.1f} MB "
                  f"({end - warm:+.2f} MB over {args.cycles} cycles)", flush=True)


if __name__ == "__main__":
    main()
