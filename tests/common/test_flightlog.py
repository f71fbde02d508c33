"""MCAP flight logs: readable back, Foxglove schemas named, and readable after the writer is killed."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from mavp.flightlog import FlightLog, LogFormatError, is_mavp_log, read_records


def test_records_round_trip_with_named_schemas_and_nan_as_null(tmp_path: Path) -> None:
    path = tmp_path / "a.mcap"
    with FlightLog(path, "test") as log:
        for i in range(300):
            log.record("/onboard/cycle", {"i": i, "solve_ms": float("nan") if i == 7 else 1.5})
    recs = [r for r in read_records(path) if r.topic == "/onboard/cycle"]
    assert [r.data["i"] for r in recs] == list(range(300))
    assert recs[7].data["solve_ms"] is None
    assert recs[0].schema == "mavp.onboard.cycle"
    assert is_mavp_log(path)


def test_a_killed_writer_leaves_a_log_readable_up_to_its_last_chunk(tmp_path: Path) -> None:
    path = tmp_path / "killed.mcap"
    code = (
        "import os\n"
        "from mavp.flightlog import FlightLog\n"
        f"log = FlightLog({str(path)!r}, 'victim')\n"
        "for i in range(20000):\n"
        "    log.record('/onboard/cycle', {'i': i, 'pad': 'x' * 40})\n"
        "os.kill(os.getpid(), 9)\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], timeout=60)
    assert proc.returncode == -9
    idx = [r.data["i"] for r in read_records(path) if r.topic == "/onboard/cycle"]
    assert idx == list(range(len(idx)))  # a gapless prefix
    assert len(idx) > 19000  # at most the last chunk (32 KiB, a few hundred records) is lost


def test_a_file_that_is_not_mcap_says_so(tmp_path: Path) -> None:
    bad = tmp_path / "notes.mcap"
    bad.write_text("hello")
    with pytest.raises(LogFormatError, match="not an MCAP"):
        list(read_records(bad))
    assert not is_mavp_log(bad)
