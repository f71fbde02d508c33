"""SIGTERM to ``mavp sim`` or ``mavp eval`` (``kill``, systemd, a CI timeout) stops the run's ground station,
simulator and onboard process too (mavp.sim.termination); before, the ground station and the lock-stepped
simulator were left running for good. Real subprocesses, loopback only."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from mavp.schema import CONFIG_DIR

REPO = Path(__file__).resolve().parents[2]


def _processes_naming(text: str) -> dict[int, str]:
    """pid -> command line of every process whose command line contains ``text`` (a run's directory)."""
    found = {}
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                cmd = (d / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
            except OSError:
                continue
            if text in cmd:
                found[int(d.name)] = cmd
    return found


def _children_of(pid: int) -> list[int]:
    """The pids whose parent is ``pid`` (e.g. ``mavp eval``'s pool workers)."""
    kids = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                ppid = int((d / "stat").read_text().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
            if ppid == pid:
                kids.append(int(d.name))
    return kids


def _alive(pid: int) -> bool:
    try:
        return (Path("/proc") / str(pid) / "stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def _stack_up(out: Path, timeout_s: float = 90.0) -> dict[int, str]:
    """Wait until a run under ``out`` has its ground, bridge and onboard processes (and the onboard log)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        procs = _processes_naming(f"--config {out}")
        names = " ".join(procs.values())
        if all(f"mavp.cli {n} " in names for n in ("ground", "bridge", "onboard")) and list(out.rglob("onboard.mcap")):
            return procs
        time.sleep(0.2)
    raise AssertionError(f"the stack did not come up under {out}")


def _terminate_and_check(proc: subprocess.Popen[bytes], out: Path) -> None:
    children = _stack_up(out)
    time.sleep(1.0)                                  # flying
    direct = _children_of(proc.pid)                  # mavp eval: its pool workers (mavp sim: none; the stack's
    proc.send_signal(signal.SIGTERM)                 # processes are its grandchildren either way)
    code = proc.wait(timeout=60)
    deadline = time.monotonic() + 20.0
    while _processes_naming(f"--config {out}") and time.monotonic() < deadline:
        time.sleep(0.2)
    left = _processes_naming(f"--config {out}")
    for pid in left:                                 # do not leave them to the next test
        os.kill(pid, signal.SIGKILL)
    assert not left, f"still running after SIGTERM: {left} (of {sorted(children)})"
    deadline = time.monotonic() + 10.0             # (multiprocessing's resource tracker leaves on its own)
    while [k for k in direct if _alive(k)] and time.monotonic() < deadline:
        time.sleep(0.2)
    stayed = {k: (Path("/proc") / str(k) / "cmdline").read_bytes()[:200] for k in direct if _alive(k)}
    assert not stayed, f"outlived mavp eval: {stayed}"
    assert code == 128 + signal.SIGTERM             # SystemExit(143), not killed by the signal (-15)
    assert not list(out.rglob("metrics.json"))     # an interrupted run records no result (resume flies it)


@pytest.mark.timeout(240)
def test_sigterm_to_mavp_sim_stops_its_three_processes(tmp_path: Path) -> None:
    out = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-m", "mavp.cli", "sim", str(CONFIG_DIR / "scenarios" /
                             "many_movers.yaml"), "--out", str(out), "--quiet"], cwd=REPO,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        _terminate_and_check(proc, out)
    finally:
        if proc.poll() is None:
            proc.kill()


@pytest.mark.timeout(300)
def test_sigterm_to_mavp_eval_stops_the_runs_being_flown_and_the_campaign_resumes(tmp_path: Path) -> None:
    out = tmp_path / "camp"
    args = [sys.executable, "-m", "mavp.cli", "eval", str(CONFIG_DIR / "campaigns" / "smoke.yaml"), "--out",
            str(out), "--jobs", "1", "--no-progress"]
    proc = subprocess.Popen(args, cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        _terminate_and_check(proc, out)
    finally:
        if proc.poll() is None:
            proc.kill()
    done = subprocess.run(args, cwd=REPO, capture_output=True, text=True, timeout=240)
    assert done.returncode == 0, done.stderr[-2000:]
    assert json.loads(done.stdout.splitlines()[0])["flown"] == 2    # the interrupted run flown again, and the other
