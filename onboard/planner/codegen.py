"""Compile CasADi functions to C with gcc -O3 and cache the shared library on disk.

The cache key is the SHA-256 of the generated C source (with the compiler command and CasADi version), so
any change to the problem, the model or the vehicle-independent structure yields a new build, and a
restart with an unchanged problem loads the cached library in milliseconds. Cache directory:
``$MAVP_CACHE_DIR`` or ``~/.cache/mavp``, subdirectory ``planner``. A first build shows progress on stderr.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Sequence
from pathlib import Path

import casadi as ca

CFLAGS = ("-O3", "-fPIC", "-shared")


class CompileError(RuntimeError):
    """gcc failed on generated code; the message carries its stderr."""


def cache_dir() -> Path:
    root = os.environ.get("MAVP_CACHE_DIR")
    base = Path(root) if root else Path.home() / ".cache" / "mavp"
    d = base / "planner"
    d.mkdir(parents=True, exist_ok=True)
    return d


def _generate(functions: Sequence[ca.Function], name: str, where: Path) -> Path:
    cg = ca.CodeGenerator(f"{name}.c", {"with_header": False})
    for f in functions:
        cg.add(f)
    cg.generate(str(where) + os.sep)
    return where / f"{name}.c"


def _progress(stop: threading.Event, what: str, t0: float) -> None:
    while not stop.wait(10.0):
        print(f"  ... still compiling {what} ({time.monotonic() - t0:.0f} s)", file=sys.stderr, flush=True)


def compile_functions(functions: Sequence[ca.Function], tag: str, progress: bool = True,
                      compiler: str = "gcc") -> list[ca.Function]:
    """Return the functions loaded from a cached (or freshly built) gcc -O3 shared library."""
    with tempfile.TemporaryDirectory(prefix="mavp_cg_") as tmp:
        src = _generate(functions, "mavp_" + tag, Path(tmp))
        text = src.read_bytes()
        h = hashlib.sha256(text + " ".join((compiler, *CFLAGS, ca.__version__)).encode()).hexdigest()[:16]
        lib = cache_dir() / f"mavp_{tag}_{h}.so"
        if not lib.exists():
            if shutil.which(compiler) is None:
                raise CompileError(f"compiler {compiler!r} not found; set solver.compile false")
            t0 = time.monotonic()
            if progress:
                print(f"planner: first build of {tag} ({len(text) // 1024} kB of C) -> {lib}",
                      file=sys.stderr, flush=True)
            stop = threading.Event()
            th = threading.Thread(target=_progress, args=(stop, tag, t0), daemon=True)
            if progress:
                th.start()
            tmp_lib = Path(tmp) / lib.name
            try:
                res = subprocess.run([compiler, *CFLAGS, str(src), "-o", str(tmp_lib), "-lm"],
                                     capture_output=True, text=True, check=False)
            finally:
                stop.set()
            if res.returncode != 0:
                raise CompileError(f"{compiler} failed on {src.name}:\n{res.stderr[-4000:]}")
            shutil.move(str(tmp_lib), str(lib.with_suffix(".tmp")))
            os.replace(lib.with_suffix(".tmp"), lib)
            if progress:
                print(f"planner: built {tag} in {time.monotonic() - t0:.1f} s", file=sys.stderr, flush=True)
    return [ca.external(f.name(), str(lib)) for f in functions]
