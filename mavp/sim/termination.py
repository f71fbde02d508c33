"""SIGTERM (``kill``, systemd, a CI job's timeout) as an orderly stop of ``mavp sim`` and ``mavp eval``.

A run's ground station, simulator and onboard process are started in sessions of their own (a Ctrl-C at the
terminal reaches only ``mavp``, which then stops them in order: :meth:`mavp.sim.run.SimRun.run`'s ``finally``).
Python's default SIGTERM ends the process at once, without ``finally`` blocks, and left those three running:
the ground station for good, the lock-stepped simulator waiting for a step that never comes. Here SIGTERM
raises SystemExit instead, so the same ``finally`` stops them; ``mavp eval`` first passes it on to its pool
workers (each stops the run it is flying). A run stopped so has no metrics.json: a resumed campaign flies it
again.
"""

from __future__ import annotations

import multiprocessing
import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType


def _exit(signum: int, frame: FrameType | None) -> None:
    raise SystemExit(128 + signum)


def _exit_with_workers(signum: int, frame: FrameType | None) -> None:
    for p in multiprocessing.active_children():  # the pool's workers (they raise SystemExit too)
        p.terminate()
    raise SystemExit(128 + signum)


def exit_on_sigterm() -> None:
    """In a pool worker (its initializer): SIGTERM raises SystemExit."""
    signal.signal(signal.SIGTERM, _exit)


@contextmanager
def sigterm_as_exit(workers: bool = False) -> Iterator[None]:
    """Within the block SIGTERM raises SystemExit(143) (after terminating this process' multiprocessing
    children, if ``workers``); the previous handler is restored after. Outside the main thread, a no-op
    (Python takes signals only there)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, _exit_with_workers if workers else _exit)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
