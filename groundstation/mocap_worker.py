"""Child process that runs one ``motioncapture`` client and prints its frames as JSON lines.

Why a process and not a thread: ``motioncapture.connect("vicon" | "optitrack", ...)`` blocks inside the
C++ SDK *holding the GIL* when no server answers (measured: a daemon thread's connect froze the whole
interpreter). In a child process it blocks only itself; the parent's watchdog reports it and can kill it.

    python -m groundstation.mocap_worker '{"kind": "vicon", "hostname": "mocap-server.local", "options": {}}'

Output, one JSON object a line, on the original stdout (file descriptor 1 is pointed at stderr so that
anything the SDKs print cannot corrupt the stream)::

    {"t": "connecting"}
    {"t": "connected"}
    {"t": "frame", "stamp_s": <time.time() on receipt>, "seq": <n>, "bodies": [[name, [x,y,z], [w,x,y,z]]]}
    {"t": "error", "text": "..."}            (then exit status 1)

The SDKs give no frame timestamps: each frame is stamped on receipt with the wall clock (comparable
across machines that run NTP), ``seq`` counts the frames this worker received.
"""

from __future__ import annotations

import json
import math
import os
import sys
import time
from typing import Any, TextIO


def _emit(out: TextIO, msg: dict[str, Any]) -> None:
    out.write(json.dumps(msg, separators=(",", ":")) + "\n")
    out.flush()


def _finite(values: list[float]) -> list[float] | None:
    return values if all(math.isfinite(v) for v in values) else None


def run(kind: str, hostname: str, options: dict[str, str], out: TextIO) -> int:
    _emit(out, {"t": "connecting"})
    try:
        import motioncapture

        mc = motioncapture.connect(kind, {"hostname": hostname, **options})
    except Exception as exc:  # the SDKs raise RuntimeError mostly; report whatever it is
        _emit(out, {"t": "error", "text": f"{type(exc).__name__}: {exc}"})
        return 1
    _emit(out, {"t": "connected"})
    seq = 0
    while True:
        try:
            mc.waitForNextFrame()
            stamp_s = time.time()
            bodies = []
            for name, body in mc.rigidBodies.items():
                p = [float(v) for v in body.position]
                r = body.rotation
                q = _finite([float(r.w), float(r.x), float(r.y), float(r.z)])
                bodies.append([str(name), p, q])
        except Exception as exc:
            _emit(out, {"t": "error", "text": f"{type(exc).__name__}: {exc}"})
            return 1
        seq += 1
        try:
            _emit(out, {"t": "frame", "stamp_s": stamp_s, "seq": seq, "bodies": bodies})
        except (BrokenPipeError, ValueError):   # the parent is gone
            return 0


def main() -> int:
    cfg = json.loads(sys.argv[1])
    out = os.fdopen(os.dup(1), "w", buffering=1)
    os.dup2(2, 1)   # SDK chatter on stdout goes to stderr
    return run(str(cfg["kind"]), str(cfg.get("hostname", "127.0.0.1")),
               {str(k): str(v) for k, v in dict(cfg.get("options", {})).items()}, out)


if __name__ == "__main__":
    sys.exit(main())
