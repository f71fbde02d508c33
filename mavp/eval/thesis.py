"""The thesis' reported numbers (SEED-NOTES "Numbers the thesis reports") and issue 6's targets, per study."""

from __future__ import annotations

from dataclasses import dataclass

# Table IV (article V-B): mean time-to-goal [s] and off-line computation [s], 4 runs
TABLE4: dict[tuple[str, str], dict[str, float | None]] = {
    ("simple_task", "nmpc"): {"offline_s": None, "time_to_goal_s": 2.65},
    ("simple_task", "pregenerated"): {"offline_s": 2.91, "time_to_goal_s": 2.25},
    ("simple_task", "minimal_swing"): {"offline_s": None, "time_to_goal_s": 7.10},
    ("slalom_task", "nmpc"): {"offline_s": None, "time_to_goal_s": 5.35},
    ("slalom_task", "pregenerated"): {"offline_s": 10.54, "time_to_goal_s": 4.85},
    ("slalom_task", "minimal_swing"): {"offline_s": None, "time_to_goal_s": 18.55},
}
# the minimal-swing baseline with eq 28's p_start read as the plan's first state (planner nav_scale_from:
# horizon; configs/campaigns/table4.yaml): the same thesis rows. Every "nmpc_<option>" method of a campaign (the
# NMPC with an option: nmpc_climb, nmpc_literal, nmpc_h2, session 18's nmpc_flight) is judged against the NMPC's
# row (mavp.eval.report).
for _task in ("simple_task", "slalom_task"):
    TABLE4[(_task, "minimal_swing_horizon")] = TABLE4[(_task, "minimal_swing")]

SOLVE_MEAN_MS_N18_2OBS = 44.0      # Fig. 15d (FORCES PRO, one i7-3610QM core)
LOOP_MEAN_MS = 66.0                # Fig. 15d
CROSSING_MIN_SEPARATION_M = {"crossing_perpendicular": 0.45, "crossing_diagonal": 0.61}   # VI-B.1
TWO_PEOPLE_MIN_FROM_LIMIT_M = 0.35  # VI-B.2
AGILE_REAL_SUCCESS = 0.77          # VI-A: 77 % of 48 real flights
STABLE_DT_S, UNSTABLE_DT_S = 0.20, 0.25     # V-C / Appendix K
STABLE_LAG_S, UNSTABLE_LAG_S = 0.10, 0.15

# issue 6 targets
HEAD_ON_MIN_N = 14                 # no collision and no workspace breach for N >= 14
AGILE_TARGET_SUCCESS = 0.95        # >= 95 % of passes with mismatch on
PASSES_PER_RUN = 6                 # three each way
MOVERS8_WALL_LIMIT_S = 600.0       # the 16-run 8-obstacle campaign under 10 minutes
MOVERS8_RUNS = 16


@dataclass(frozen=True)
class Verdict:
    target: str
    ours: str
    met: bool | None               # None: not run / not measurable

    @property
    def mark(self) -> str:
        return {True: "met", False: "**NOT met**", None: "not run"}[self.met]


def table4_row(task: str, method: str) -> dict[str, float | None]:
    """The thesis' Table IV row for a campaign's task and method ({} if it has none)."""
    key = "nmpc" if is_nmpc(method) else method
    return dict(TABLE4.get((task, key), {}))


def is_nmpc(method: str | None) -> bool:
    """The NMPC, or the NMPC with an option ("nmpc_<option>", configs/campaigns/table4.yaml)."""
    return method is not None and (method == "nmpc" or str(method).startswith("nmpc_"))
