"""Compile CasADi functions to C with gcc -O3 and cache the shared library on disk (the planner's solvers and
the estimator's sigma-point propagation use it; it lived in ``onboard.planner`` until session 28).

The cache key is the SHA-256 of the generated C source (with the compiler command and CasADi version), so
any change to the problem, the model or the vehicle-independent structure yields a new build, and a
restart with an unchanged problem loads the cached library in milliseconds. Cache directory:
``$MAVP_CACHE_DIR`` or ``~/.cache/mavp``, subdirectory ``planner`` (its name kept, so existing caches hold).
A first build shows progress on stderr.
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
import numpy as np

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


def build_shared(source: str | bytes, tag: str, extra_flags: Sequence[str] = (), progress: bool = True,
                 compiler: str = "gcc") -> Path:
    """The path of a cached (or freshly built) gcc -O3 shared library made of C ``source``."""
    text = source.encode() if isinstance(source, str) else source
    flags = (*CFLAGS, *extra_flags)
    h = hashlib.sha256(text + " ".join((compiler, *flags, ca.__version__)).encode()).hexdigest()[:16]
    lib = cache_dir() / f"mavp_{tag}_{h}.so"
    if lib.exists():
        return lib
    if shutil.which(compiler) is None:
        raise CompileError(f"compiler {compiler!r} not found; set solver.compile false")
    t0 = time.monotonic()
    if progress:
        print(f"planner: first build of {tag} ({len(text) // 1024} kB of C) -> {lib}", file=sys.stderr, flush=True)
    stop = threading.Event()
    th = threading.Thread(target=_progress, args=(stop, tag, t0), daemon=True)
    if progress:
        th.start()
    with tempfile.TemporaryDirectory(prefix="mavp_cg_") as tmp:
        src = Path(tmp) / f"mavp_{tag}.c"
        src.write_bytes(text)
        tmp_lib = Path(tmp) / lib.name
        try:
            # the library flags go after the source so the linker resolves its symbols from them
            cmd = [compiler, *CFLAGS, str(src), "-o", str(tmp_lib), *extra_flags, "-lm"]
            res = subprocess.run(cmd, capture_output=True, text=True, check=False)
        finally:
            stop.set()
        if res.returncode != 0:
            raise CompileError(f"{compiler} failed on {src.name}:\n{res.stderr[-4000:]}")
        shutil.move(str(tmp_lib), str(lib.with_suffix(".tmp")))
        os.replace(lib.with_suffix(".tmp"), lib)
    if progress:
        print(f"planner: built {tag} in {time.monotonic() - t0:.1f} s", file=sys.stderr, flush=True)
    return lib


def compile_functions(functions: Sequence[ca.Function], tag: str, progress: bool = True,
                      compiler: str = "gcc") -> list[ca.Function]:
    """Return the functions loaded from a cached (or freshly built) gcc -O3 shared library."""
    with tempfile.TemporaryDirectory(prefix="mavp_cg_") as tmp:
        text = _generate(functions, "mavp_" + tag, Path(tmp)).read_bytes()
    lib = build_shared(text, tag, progress=progress, compiler=compiler)
    return [ca.external(f.name(), str(lib)) for f in functions]


class NumpyCall:
    """Call a casadi Function on numpy arrays through its zero-copy buffer interface.

    ``f(*args)`` with numpy arguments converts each output from a DM (~0.1 ms per 10k entries here, more than
    the compiled function itself); this keeps one column-major buffer per input and output, fills the inputs,
    evaluates in place and returns the outputs as numpy arrays (copies, shaped as casadi's). :meth:`raw` returns
    the flat output buffers themselves (no copy; overwritten by the next call), for callers that read them
    at once or hand their fixed addresses to C."""

    def __init__(self, f: ca.Function) -> None:
        self.f = f
        self._buf, self._eval = f.buffer()
        self._in = [np.zeros(f.numel_in(i)) for i in range(f.n_in())]
        for i in range(f.n_in()):
            if not f.sparsity_in(i).is_dense():
                raise ValueError(f"{f.name()}: input {f.name_in(i)} is sparse; NumpyCall needs dense inputs")
            self._buf.set_arg(i, memoryview(self._in[i].data))
        # per input: its buffer seen as (cols, rows), the transpose of the column-major matrix
        self._in_views = [b.reshape(f.size2_in(i), f.size1_in(i)) for i, b in enumerate(self._in)]
        self._in_shapes = [(f.size1_in(i), f.size2_in(i)) for i in range(f.n_in())]
        self._out, self._shape, self._scatter = [], [], []
        for i in range(f.n_out()):
            sp = f.sparsity_out(i)
            self._out.append(np.zeros(sp.nnz()))
            self._shape.append((sp.size1(), sp.size2()))
            self._scatter.append(None if sp.is_dense() else (np.array(sp.row()), np.array(sp.get_col())))
            self._buf.set_res(i, memoryview(self._out[i].data))

    def raw(self, *args: np.ndarray) -> list[np.ndarray]:
        """Evaluate; the outputs' own flat buffers (nonzeros, column-major), overwritten by the next call."""
        for view, a, (rows, cols) in zip(self._in_views, args, self._in_shapes, strict=True):
            view[:] = np.asarray(a, float).reshape(rows, cols).T
        self._eval()
        return self._out

    def __call__(self, *args: np.ndarray) -> list[np.ndarray]:
        self.raw(*args)
        res = []
        for out, (r, c), sc in zip(self._out, self._shape, self._scatter, strict=True):
            if sc is None:
                res.append(out.reshape(c, r).T.copy())
            else:
                d = np.zeros((r, c))
                d[sc[0], sc[1]] = out
                res.append(d)
        return res
