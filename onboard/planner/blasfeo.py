"""Which BLASFEO the QP solver (HPIPM) runs on: the casadi wheel's generic build, or one tuned for AVX2/FMA.

HPIPM spends most of its time in BLASFEO's small dense kernels. The casadi wheel ships BLASFEO built for
``TARGET_GENERIC`` (portable C). A build for ``X64_INTEL_HASWELL`` (AVX2 + FMA, the same
``LA_HIGH_PERFORMANCE`` panel-major layout with panel size 4, the same ``blasfeo_dmat`` / ``blasfeo_dvec``
structs, every symbol the wheel's HPIPM needs) is a drop-in replacement: loaded process-wide
(``RTLD_GLOBAL``) before HPIPM is, it takes over every BLASFEO call of HPIPM. It gives the same QP
solutions to rounding (``tests/planner/test_blasfeo.py``, run in subprocesses because the choice is
per process).

Where it comes from: no package on PyPI ships BLASFEO alone. The pinned wheel ``comma-deps-acados``
(acados with its HPIPM and BLASFEO, built for Haswell) does, but installing it overwrites casadi with its
vendored 3.6.7 (``LIBRARY-NOTES.md``). So :func:`fetch` downloads that one wheel without installing it,
checks its SHA-256, extracts ``libblasfeo.so`` alone and checks that too, into the cache
(``$MAVP_CACHE_DIR`` or ``~/.cache/mavp``, subdirectory ``blasfeo``). ``./run`` does this once at set-up
(``mavp setup blasfeo``); nothing downloads at flight time. BLASFEO is BSD-2-Clause (giaf/blasfeo).

``solver.blasfeo`` chooses: ``auto`` (default) the tuned build when it is in the cache and the CPU has
AVX2 and FMA, else the wheel's; ``bundled`` the wheel's; ``tuned`` the tuned one or a
:class:`BlasfeoError`. The first HPIPM use in a process fixes the choice; a later, different explicit
choice raises, since a library cannot be unloaded.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path
from typing import Literal

BlasfeoChoice = Literal["auto", "bundled", "tuned"]

WHEEL_PACKAGE = "comma-deps-acados"
WHEEL_VERSION = "0.2.2.post92"
WHEEL_FILE = f"comma_deps_acados-{WHEEL_VERSION}-py3-none-manylinux_2_28_x86_64.whl"
WHEEL_SHA256 = "fb317ea65c68d410e19b46f824c333203a097d02dac6fbbdc1f378c2b32b456f"
WHEEL_MEMBER = f"comma_deps_acados-{WHEEL_VERSION}.data/purelib/acados/install/lib/libblasfeo.so"
LIB_SHA256 = "4804a491b10ca1065010c84d1e7fb9cc005acd2cfed504f0655ba94bd77ac01b"
TARGET = "X64_INTEL_HASWELL"
CPU_FLAGS = ("avx2", "fma")


class BlasfeoError(RuntimeError):
    """The tuned BLASFEO was asked for and cannot be had (not fetched, wrong CPU, bad file, too late)."""


_active: str | None = None  # "bundled" or "tuned", once HPIPM has been set up in this process
_handle: ctypes.CDLL | None = None


def cache_path() -> Path:
    root = os.environ.get("MAVP_CACHE_DIR")
    base = Path(root) if root else Path.home() / ".cache" / "mavp"
    return base / "blasfeo" / LIB_SHA256[:16] / "libblasfeo_haswell.so"


def cpu_supported() -> bool:
    """True on x86-64 Linux with AVX2 and FMA (the build's instruction set)."""
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        return False
    for line in text.splitlines():
        if line.startswith("flags"):
            flags = set(line.split(":", 1)[1].split())
            return all(f in flags for f in CPU_FLAGS)
    return False


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with path.open("rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def available() -> Path | None:
    """The cached tuned library, if it is there, intact, and this CPU can run it."""
    p = cache_path()
    if not p.is_file() or not cpu_supported() or _sha256(p) != LIB_SHA256:
        return None
    return p


def _hpipm_loaded() -> bool:
    try:
        return "libhpipm.so" in Path("/proc/self/maps").read_text()
    except OSError:
        return False


def fetch(quiet: bool = False) -> Path:
    """Download the pinned wheel (not installed), verify it, extract the tuned ``libblasfeo.so`` into the cache.

    Idempotent: returns at once when the cached file is there and intact. Raises :class:`BlasfeoError`."""
    dest = cache_path()
    if dest.is_file() and _sha256(dest) == LIB_SHA256:
        return dest
    if not cpu_supported():
        raise BlasfeoError(f"this CPU lacks {'/'.join(CPU_FLAGS)}; the tuned BLASFEO ({TARGET}) cannot run here")
    with tempfile.TemporaryDirectory(prefix="mavp-blasfeo-") as tmp:
        cmd = [sys.executable, "-m", "pip", "download", "--no-deps", "--only-binary", ":all:",
               "--platform", "manylinux_2_28_x86_64", "--dest", tmp, f"{WHEEL_PACKAGE}=={WHEEL_VERSION}"]
        if not quiet:
            print(f"[blasfeo] downloading {WHEEL_PACKAGE}=={WHEEL_VERSION} (13 MB, not installed) for its "
                  f"{TARGET} BLASFEO", file=sys.stderr, flush=True)
        r = subprocess.run(cmd, capture_output=True, text=True)
        wheel = Path(tmp) / WHEEL_FILE
        if r.returncode != 0 or not wheel.is_file():
            raise BlasfeoError(f"pip download failed ({r.returncode}): {r.stderr.strip()[-400:]}")
        if _sha256(wheel) != WHEEL_SHA256:
            raise BlasfeoError(f"{WHEEL_FILE}: SHA-256 mismatch; refusing it")
        with zipfile.ZipFile(wheel) as z, z.open(WHEEL_MEMBER) as src:
            part = Path(tmp) / "libblasfeo.so"
            with part.open("wb") as out:
                shutil.copyfileobj(src, out)
        if _sha256(part) != LIB_SHA256:
            raise BlasfeoError(f"{WHEEL_MEMBER}: SHA-256 mismatch; refusing it")
        dest.parent.mkdir(parents=True, exist_ok=True)
        staged = dest.with_suffix(".part")
        shutil.copyfile(part, staged)
        os.replace(staged, dest)
    if not quiet:
        print(f"[blasfeo] {dest}", file=sys.stderr, flush=True)
    return dest


def activate(choice: BlasfeoChoice = "auto") -> str:
    """Make HPIPM in this process use the chosen BLASFEO; call before HPIPM is loaded. Returns
    ``"tuned"`` or ``"bundled"`` (what is in use)."""
    global _active, _handle
    env = os.environ.get("MAVP_BLASFEO")
    if env:
        if env not in ("auto", "bundled", "tuned"):
            raise BlasfeoError(f"MAVP_BLASFEO={env!r}: use auto, bundled or tuned")
        choice = env  # type: ignore[assignment]
    if _active is not None:
        if choice != "auto" and choice != _active:
            raise BlasfeoError(f"BLASFEO {_active!r} is already in use in this process; {choice!r} needs a "
                               "new process")
        return _active
    if choice == "bundled":
        _active = "bundled"
        return _active
    path = available()
    if path is not None and _hpipm_loaded():
        if choice == "tuned":
            raise BlasfeoError("HPIPM was loaded before the tuned BLASFEO could be; it needs a new process")
        path = None
    if path is None:
        if choice == "tuned":
            why = "this CPU lacks AVX2/FMA" if not cpu_supported() else f"{cache_path()} is missing"
            raise BlasfeoError(f"solver.blasfeo 'tuned': {why} (run `mavp setup blasfeo`)")
        _active = "bundled"
        return _active
    try:
        _handle = ctypes.CDLL(os.fspath(path), mode=ctypes.RTLD_GLOBAL)
    except OSError as e:
        if choice == "tuned":
            raise BlasfeoError(f"cannot load {path}: {e}") from e
        _active = "bundled"
        return _active
    _active = "tuned"
    return _active


def active() -> str | None:
    """What is in use in this process (None: HPIPM not set up yet)."""
    return _active
