"""The campaign figures (matplotlib, PNG), named after the thesis' figures they mirror."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from mavp.eval.aggregate import Group


def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def against(groups: Sequence[Group], x_key: str, line_key: str | None, out: Path, title: str,
            panels: Sequence[tuple[str, str]] = (("solve_median_ms", "NMPC solve time, median per run [ms]"),
                                                 ("time_to_goal_s", "time-to-goal [s]"))) -> Path:
    """Fig. 7 / Fig. 9 style: each panel a per-run quantity against ``x_key``; one line per (line, variant),
    per-run points scattered, the median joined."""
    plt = _plt()
    fig, axes = plt.subplots(1, len(panels), figsize=(5.5 * len(panels), 4.0), squeeze=False)
    lines: dict[tuple[Any, str], list[Group]] = {}
    for g in groups:
        lines.setdefault((g.values.get(line_key) if line_key else None, g.variant), []).append(g)
    for ax, (key, label) in zip(axes[0], panels, strict=True):
        for i, ((lv, variant), gs) in enumerate(sorted(lines.items(), key=lambda kv: (str(kv[0][0]), kv[0][1]))):
            gs = sorted(gs, key=lambda g: float(g.values[x_key]))
            xs = np.array([float(g.values[x_key]) for g in gs])
            off = (i - (len(lines) - 1) / 2) * 0.08 * (float(np.ptp(xs)) / max(len(xs) - 1, 1) if len(xs) > 1 else 1.0)
            name = f"{variant}" + (f", {line_key}={lv}" if line_key else "")
            med = [g.median(key) for g in gs]
            ax.plot(xs + off, [np.nan if m is None else m for m in med], "-o", label=name, ms=4)
            for x, g in zip(xs, gs, strict=True):
                c = g.col(key)
                ax.scatter(np.full(len(c), x + off), c, s=8, alpha=0.35)
        ax.set_xlabel(x_key)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=7)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def series(groups: Sequence[Group], out: Path, title: str, label_key: str,
           panels: Sequence[tuple[Sequence[str], str]], first_seed_only: bool = True) -> Path:
    """Fig. 12 / K-2 / K-3 / 15 style: time series of one run per group (the first seed)."""
    plt = _plt()
    fig, axes = plt.subplots(len(panels), 1, figsize=(9, 2.6 * len(panels)), squeeze=False, sharex=True)
    for g in groups:
        for r in (g.rows[:1] if first_seed_only else g.rows):
            s = r.get("series") or {}
            t = s.get("t_s")
            if not t:
                continue
            for ax, (keys, _label) in zip(axes[:, 0], panels, strict=True):
                for k in keys:
                    y = s.get(k)
                    if y is None:
                        continue
                    yy = np.array([np.nan if v is None else v for v in y], float)
                    ax.plot(t[:len(yy)], yy, lw=1.0, label=f"{g.variant} {label_key}={g.values.get(label_key)} {k}"
                            if len(keys) > 1 else f"{g.variant} {label_key}={g.values.get(label_key)}")
    for ax, (_keys, label) in zip(axes[:, 0], panels, strict=True):
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[-1][0].set_xlabel("time from mission start [s]")
    axes[0][0].legend(fontsize=6, ncol=2)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def pass_clearance(groups: Sequence[Group], out: Path, title: str) -> Path:
    """Fig. 13 style: least clearance to the obstacle in each pass (1, 2, 3 one way; 1', 2', 3' back)."""
    plt = _plt()
    fig, axes = plt.subplots(1, max(1, len(groups)), figsize=(4.2 * max(1, len(groups)), 3.6), squeeze=False)
    for ax, g in zip(axes[0], groups, strict=False):
        for r in g.rows:
            ps = r.get("passes") or []
            ys = [np.nan if p.get("min_clearance_m") is None else p["min_clearance_m"] for p in ps]
            ax.plot(range(1, len(ys) + 1), ys, "-o", ms=4, alpha=0.7, label=f"seed {r['seed']}")
        ax.axhline(0.0, color="k", lw=0.8)
        ax.set_title(f"{g.case} ({g.variant})", fontsize=8)
        ax.set_xlabel("pass")
        ax.set_ylabel("min clearance to the obstacle [m]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
