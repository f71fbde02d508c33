"""Planner configuration (``configs/planner/*.yaml``): the NMPC problem's numbers and the solver's options.

Every field carries its unit in its name and cites where its default comes from (article III, Table III,
Section IV, SEED-NOTES). Unknown keys are refused with the legal keys listed (:class:`mavp.schema.StrictModel`),
so a misspelled weight never silently falls back to its default.
"""

from __future__ import annotations

from enum import StrEnum
from pathlib import Path
from typing import Literal

from pydantic import Field, model_validator

from mavp.schema import CONFIG_DIR, StrictModel, load_yaml

PLANNER_DIR = CONFIG_DIR / "planner"
DEFAULT_PLANNER = "default"


class Weights(StrictModel):
    """Cost weights of eq 40-41 (Table III). The slack weight follows Table III (1e4; Table 10-1 says 1e5,
    SEED-NOTES erratum 6: either is 'very large', 1e4 keeps the QP better scaled)."""

    navigation: float = Field(default=1.0, ge=0, description="w_nav, terminal normalised distance, eq 28")
    inputs: float = Field(default=0.01, ge=0, description="w_in, eq 32")
    climb_input: float | None = Field(
        default=None, ge=0, description="ours, opt-in: w_in for the climb-rate command alone [per (m/s)^2]; null: "
        "inputs, the thesis (eq 32's I_3 weighs a radian of tilt and a m/s of climb alike). With eq 28 "
        "normalised by the task's length, the thesis' weight leaves a height error near the goal nearly "
        "unpriced: from 0.45 m above a goal 5 m from the start the plan descends at ~0.06 m/s (1.33 m after 2 s, "
        "1.10 m after 8 s); at 0.001 it is at 1.07 m after 2 s. Not the default: the nominal slalom takes 5.55 s "
        "against 5.33, and among two people it moved the closest approaches both ways (README)")
    potential_field: float = Field(default=1.2, ge=0, description="w_pf, eq 29")
    swing: float = Field(default=0.001, ge=0, description="w_swing, eq 33")
    steering: float = Field(default=0.05, ge=0, description="w_steer, eq 31 (used only if steering on)")
    slack: float = Field(default=1.0e4, gt=0, description="w_slack, linear (exact) penalty on slacks")
    wall_slack: float = Field(
        default=1.0, ge=1, description="the workspace slacks (s_q, s_l: walls, floor, ceiling) cost this many "
        "times w_slack. 1: the thesis (one price). Ours, > 1: walls are physical, a person's buffer beta_o is "
        "not, so a plan that cannot keep both gives up buffer first. Measured at 10: among 8 movers on the "
        "mismatched plant, given-up buffer became contact (3 of 4 runs touched a mover, 1 of 4 at 1)")
    wall_field: float = Field(
        default=0.0, ge=0, description="ours: a potential field like eq 29 on the walls: quadrotor and payload "
        "closer than workspace.wall_field_m to a side wall pay w ((distance - margin) / margin)^2 per stage, "
        "while a person (an obstacle not of kind static) is in the slots (with static structure only it is off: "
        "the slalom's gates lie against the walls). It keeps room to dodge walkers, who pin the vehicle to walls "
        "and corners: 30-minute soaks at 0.5, seed 0: 1 contact (10 at 0), seed 1: 10. 0: off (the thesis), the "
        "default: at 0.5 a person met head-on in the 3 m wide room left the vehicle stuck by the wall")
    navigation_stage: float = Field(
        default=0.0, ge=0, description="eq 28 also as a stage cost (not the thesis' NMPC; 0 = off). The "
        "pre-generated baseline uses it so a long-horizon plan arrives early instead of at t = N dt")


class Limits(StrictModel):
    """State and input bounds (eq 35-36). Inputs: Table II; state bounds are not given by the thesis,
    chosen here generously so they only catch a diverging plan."""

    tilt_max_deg: float = Field(default=15.0, gt=0, le=35, description="|pitch|, |roll| commands; 20 agile")
    climb_rate_max_m_s: float = Field(default=1.0, gt=0, description="|climb-rate command|")
    swing_angle_max_deg: float = Field(default=60.0, gt=0, lt=89, description="|theta_l|, |phi_l|")
    swing_rate_max_rad_s: float = Field(default=8.0, gt=0, description="|theta_l_dot|, |phi_l_dot|")
    speed_max_m_s: float = Field(default=4.0, gt=0, description="|vx|, |vy|, |vz| of the quadrotor")
    disturbance_max_n: float = Field(
        default=0.5, ge=0, description="ours: |external force| per axis the planner's model accepts from the "
        "estimator (offset-free MPC; 0.5 N tilts a 0.51 kg system ~6 deg); larger estimates are clipped")


class Workspace(StrictModel):
    """Cuboid workspace of eq 38-39 in ENU [m] (thesis: 6.0 x 3.0 x 2.6 m, origin at floor centre)."""

    min_enu_m: tuple[float, float, float] = (-3.0, -1.5, 0.0)
    max_enu_m: tuple[float, float, float] = (3.0, 1.5, 2.6)
    body_margin: bool = Field(
        default=False, description="shrink the box by each body's radius (quadrotor for p_q, payload for p_l; "
        "vehicle file), so bodies, not only centres (eq 38-39), stay inside. Off by default: in the thesis' "
        "3 m wide room, whose width S_e (1.4 m semi-axis) already spans, it slowed the head-on swap from "
        "4.5 s to 7-9 s")
    wall_field_m: float = Field(
        default=0.4, gt=0, description="ours: reach of the wall field (weights.wall_field) from the side walls "
        "(x and y; the floor and ceiling have none: the payload hangs 0.77 m below) [m]")
    tracking_margin_m: float = Field(
        default=0.10, ge=0, description="plans keep the bodies this much further inside: the potential field "
        "pushes a plan onto a wall or the ceiling, and a plan riding a bound leaves no room for the plant's "
        "tracking error. The physical violation (measured state, III-A.2) is judged without it")
    swing_envelope: bool = Field(
        default=True, description="ours: the plan's last state must also keep the payload's free-swing reach "
        "inside the side walls (x, y): quadrotor +- l sin(A), A the swing amplitude of each angle as a linear "
        "pendulum, A = sqrt(angle^2 + (l / g) rate^2), soft with the payload's workspace slack. A terminal set: "
        "a short horizon (N = 14: 0.7 s, 40 % of a 1.76 s swing period) otherwise ends plans with a swing "
        "that carries the payload through a wall after the horizon. False: the thesis (eq 38-39 only)")

    @model_validator(mode="after")
    def _ordered(self) -> Workspace:
        if any(lo >= hi for lo, hi in zip(self.min_enu_m, self.max_enu_m, strict=True)):
            raise ValueError(f"workspace min {self.min_enu_m} must be below max {self.max_enu_m}")
        return self


class Obstacles(StrictModel):
    """Obstacle handling (article II-C, III-C.5). Slots are fixed so the problem never changes shape."""

    slots: int = Field(default=8, ge=1, le=32, description="obstacle slots in the compiled problem")
    detection_range_m: float = Field(default=3.5, gt=0, description="obstacles farther are dropped")
    buffer_m: float = Field(default=0.2, ge=0, description="beta_o of S_o (> body radius r_c)")
    person_buffer_m: float | None = Field(
        default=None, ge=0, description="ours: beta_o for people (kind person or moving), who turn and speed up "
        "where the constant-velocity prediction says not; null: buffer_m")
    static_buffer_m: float | None = Field(
        default=None, ge=0, description="ours: beta_o for static structure (kind static), surveyed and still; "
        "null: buffer_m")
    expanded_buffer_m: float = Field(default=1.0, ge=0, description="beta_e of S_e (>> beta_o); the thesis' "
                                     "value for people (VI-B)")
    static_expanded_buffer_m: float | None = Field(
        default=0.3, ge=0, description="ours: beta_e for static structure (kind static), for which the thesis "
        "gives none (V-B, VI-A); null: expanded_buffer_m. With 1.0 the field of a frame or a bar is a basin the "
        "vehicle stops in before it (configs/scenarios/agile_window.yaml)")
    cable_buffer_m: float = Field(default=0.0, ge=0, description="buffer of the cable's S_o (thesis: 0)")
    planar_field: bool = Field(
        default=True, description="ours: an obstacle whose S_o spans the room's height (nothing passes over or "
        "under it) repels horizontally only (S_e's vertical semi-axis made very long): the vertical part of "
        "eq 29's gradient pushed plans onto the ceiling or the payload onto the floor")
    planar_collision: bool = Field(
        default=True, description="ours: such an obstacle's collision set S_o (eq 37, for all three bodies) is "
        "the vertical cylinder around its ellipsoid (S_o's vertical semi-axis made very long): it contains S_o, "
        "so it is safer, and its constraint has no vertical gradient; with the ellipsoid, a slackened "
        "constraint drove the vehicle up to the ceiling or down to the floor, against the workspace bounds")
    reflect_at_walls: bool = Field(
        default=True, description="ours: predict obstacles at constant velocity reflected at the workspace "
        "walls (their footprint stays inside), as people in a room turn back; false: straight on (thesis)")
    moving_growth_m_s: float = Field(
        default=0.0, ge=0, description="ours, off by default: a moving obstacle's S_o (and the cable's) widens "
        "horizontally by this much per second of prediction, k dt ahead, as a person may turn or speed up where "
        "constant velocity says not; stage 0 is unchanged. Measured at 0.6 m/s, cap 0.3 m: the soak's contact "
        "rate was unchanged (0.41 against 0.43 per minute) and the RTI collided in a 4-mover bench scene where "
        "IPOPT did not (cap 0.15 m: 8-mover time-to-goal 7.5 % behind IPOPT)")
    moving_growth_cap_m: float = Field(default=0.3, ge=0, description="the widening's largest value")
    closing_field_cap_m: float = Field(
        default=0.0, ge=0, description="ours, off by default (0): a person's (any obstacle not of kind static, "
        "walking or standing) potential-field set S_e widens horizontally, at every stage, by the distance that "
        "cancels the measured closing speed v_c (the vehicle's horizontal velocity relative to the person's, "
        "along the line between them) at the tilt limit's deceleration, v_c^2 / (2 g tan(tilt_max)), up to this "
        "[m]: a short horizon then sees a fast approach earlier. Measured at 1.0 m with the thesis' planner among "
        "two people (session 22, 24 runs with it, 18 without): no fewer runs came nearer than 0.35 m to S_o")
    closing_collision_cap_m: float = Field(
        default=0.0, ge=0, description="ours, off by default (0): the same widening for the collision set S_o "
        "(and the cable's), up to this [m]")
    moving_speed_m_s: float = Field(default=0.05, ge=0, description="an obstacle faster than this is moving")

    def buffer_for(self, kind: str) -> float:
        """beta_o of S_o for an obstacle of this kind (``ObstacleEstimate.kind``)."""
        if kind == "static":
            return self.buffer_m if self.static_buffer_m is None else self.static_buffer_m
        return self.buffer_m if self.person_buffer_m is None else self.person_buffer_m

    def expanded_for(self, kind: str) -> float:
        """beta_e of S_e (the potential field's ellipsoid, eq 29) for an obstacle of this kind."""
        if kind == "static" and self.static_expanded_buffer_m is not None:
            return self.static_expanded_buffer_m
        return self.expanded_buffer_m


class Steering(StrictModel):
    """Goal-directed assistive steering (eq 30-31); off by default as in all thesis studies after V-A1."""

    enabled: bool = False
    directions: int = Field(default=8, ge=3, le=72, description="n_d candidate directions")
    range_m: float = Field(default=3.5, gt=0, description="free-direction look-ahead range")
    speed_eps_m_s: float = Field(default=0.1, gt=0, description="smoothing of the heading at v = 0")


class Refuge(StrictModel):
    """Ours, on by default (session 13): steer for the roomiest reachable spot when a person walks at the
    vehicle (:mod:`onboard.planner.refuge`); off flies the thesis."""

    enabled: bool = True
    lookahead_s: float = Field(default=3.0, gt=0, description="how far ahead people are predicted [s]")
    threat_m: float = Field(default=0.5, ge=0, description="a person whose predicted S_o comes this near the "
                            "vehicle held still (horizontally) is a threat [m]")
    min_speed_m_s: float = Field(default=0.2, ge=0, description="slower people are no threat")
    grid_m: float = Field(default=0.25, gt=0, description="spacing of the candidate refuges [m]")
    wall_margin_m: float = Field(default=0.4, ge=0, description="candidates keep this far off the side walls [m]")
    speed_m_s: float = Field(default=1.0, gt=0, description="the assumed flight speed to a refuge [m/s]")
    enough_m: float = Field(default=0.4, gt=0, description="clearance beyond this counts no more: of the "
                            "refuges that keep it, the nearest the goal (not the farthest corner) [m]")
    switch_gain_m: float = Field(default=0.1, ge=0, description="a new refuge must score this much better [m]")
    field_scale: float = Field(
        default=0.1, ge=0, le=1, description="w_pf x this while a refuge is flown (the collision constraints "
        "unchanged). The field pushes away from the person, which in a corner is into the walls: at 1 the "
        "plan for a refuge past a person walking into the corner turned back every few periods and the "
        "vehicle stayed cornered (10.9 cm out of the room, in contact); at 0.1 it left, 0.52 m clear. 1: off")
    field_scale_wall_m: float | None = Field(
        default=None, gt=0, description="if set, the field is scaled only while the quadrotor is within this "
        "distance (horizontal) of a side wall, where its push away from the person goes into the wall, and keeps "
        "its weight in the open [m]. Measured at 0.6 (sessions 14-15): two people (thesis VI-B.2, 4 seeds) kept "
        "0.43 m from S_o at worst instead of -0.03 m, but the field's full weight in the open pushed the vehicle "
        "to the walls: 1 cm workspace exits among 2-8 movers and in the head-on swap (none with None) and 2 of "
        "16 8-mover runs in contact (1 with None). None (default): scaled wherever a refuge is flown")


class Deadlock(StrictModel):
    """Breaking a symmetric stall (ours; :meth:`onboard.planner.planner.Planner._stall_guess`). An obstacle
    exactly on the line to the goal is a saddle of eq 26-29: the potential field has no lateral gradient
    there, so a local method (RTI warm-started from its own shifted plan) halts in front of it for as long as
    the symmetry lasts (for ever on an exact model). After ``cycles`` stalled periods the next warm start is
    replaced by a rollout that tilts sideways (towards the nearer free gap across the blocking obstacle,
    :mod:`onboard.planner.stall`; equal gaps: away from its centre, else the roomier side, else left:
    deterministic); from there the Gauss-Newton model sees a lateral gradient and commits."""

    enabled: bool = True
    speed_m_s: float = Field(default=0.2, gt=0, description="stalled: horizontal speed below this")
    progress_m: float = Field(default=0.1, ge=0, description="and the plan ends less than this much closer to "
                              "the goal than it starts")
    goal_distance_m: float = Field(default=0.4, gt=0, description="and the goal is farther than this")
    cycles: int = Field(default=6, ge=1, description="stalled periods in a row before the biased guess")
    tilt_deg: float = Field(default=4.0, gt=0, description="sideways tilt of the biased guess")
    min_gap_m: float = Field(default=0.1, gt=0, description="ours: the narrowest clear stretch (outside every "
                             "S_o, inside the walls less the quadrotor's radius) that counts as a gap when the "
                             "breaker picks its side")
    detour_s: float = Field(default=3.0, ge=0, description="ours: after a stall, or ahead of a gate "
                            "(detour_ahead_m), steer for the gap's middle instead of the goal for up to this long "
                            "(0: no detours, only the sideways warm start)")
    detour_reach_m: float = Field(default=0.5, gt=0, description="a detour ends this close (horizontally) to "
                                  "its gap point")
    detour_field_scale: float = Field(default=0.1, ge=0, le=1, description="ours: w_pf is scaled by this "
                                      "during a detour (the collision constraints, eq 37, are unchanged)")
    detour_stage_weight: float = Field(default=0.5, ge=0, description="ours: weights.navigation_stage during "
                                       "a detour (with eq 28 terminal only the plan put off leaving)")
    detour_ahead_m: float = Field(default=1.5, ge=0, description="ours: detour at once, before any stall, when "
                                  "the line to the goal enters a static obstacle's S_o within this distance, the "
                                  "only way past is one side (a gate) and the gap's point is closer to the goal "
                                  "(0: only after a stall)")
    detour_ahead_veer_m: float = Field(default=0.05, ge=0, description="no detour ahead when the last plan's "
                                       "end is already this far to the gap's side of the line to the goal")
    detour_static_speed_m_s: float = Field(default=0.05, gt=0, description="ours: detours only round static "
                                           "structure (kind static) slower than this, never round a person")
    symmetric_offset_m: float = Field(
        default=0.02, ge=0, description="ours: do not wait for the stall when it is certain: an obstacle ahead "
        "whose centre lies within this distance of the line to the goal, and a fresh plan that deviates less than "
        "this from that line, take the biased guess at once (0: off)")


class SwingUp(StrictModel):
    """Ours, on by default: pump the payload's swing sideways while short of static structure that the hanging
    load cannot clear but a swung one can (the high bar, VI-A; :mod:`onboard.planner.swing_up`). Off: at the
    thesis' N = 18, Δt = 0.05 s the plan stops in front of such a bar (the thesis' "deadlock"); a horizon of a
    whole swing period (N = 36) finds the pass without it, at twice the solve cost."""

    enabled: bool = True
    range_m: float = Field(default=1.5, gt=0, description="the obstacle's centre is at most this far ahead "
                           "along the line to the goal [m]")
    offset_m: float = Field(default=0.5, gt=0, description="the goal's sideways offset against the payload's "
                            "sideways swing rate [m]")


class Scout(StrictModel):
    """Ours, on by default (session 26): while a person walks at the vehicle (the refuge's threat test, its
    ``lookahead_s``, ``threat_m`` and ``min_speed_m_s``), fly a long-horizon plan searched from several starts on
    coarse stages instead of the fine plan and the refuge (:mod:`onboard.planner.scout`); off: the refuge then."""

    enabled: bool = True
    horizon: int = Field(default=30, ge=2, le=200, description="coarse stages (30 x 0.15 s: a 4.5 s horizon; "
                         "session 29: with 20, a 3 s horizon, the vehicle waited in a corner while a mover walked "
                         "into it and met it on the way out, 1 of 16 runs among 8 movers on each plant)")
    dt_s: float = Field(default=0.15, gt=0, description="coarse stage length [s]")
    starts: int = Field(default=9, ge=1, le=33, description="the previous plan shifted, plus starts - 1 guesses "
                        "tilting at the limit in evenly spaced directions (8: every 45 deg; with 4, one of 32 "
                        "recorded many_movers runs met a mover on the north wall that 8 directions avoid)")
    guess_tilt_s: float | None = Field(
        default=1.5, gt=0, description="each tilt guess tilts at the limit this long, at most half the horizon, "
        "then levels [s] (1.5: as in the 3 s search of sessions 25-28); null: half the horizon")
    iterations: int = Field(default=5, ge=1, description="Gauss-Newton SQP iterations a start")
    guesses_per_period: int = Field(
        default=1, ge=1, description="tilt guesses tried each period beside the previous plan, in turn (all "
        "starts - 1 when the search begins afresh); starts - 1: every guess every period")
    refresh_slack: float | None = Field(
        default=None, ge=0, description="ours, off by default (null): when a search from the previous plan (and "
        "this period's guesses) finds no plan needing less slack than this (eq 37's s_c, a depth into S_o as a "
        "fraction of the quadric; or a wall's), every other tilt guess is tried that period too, as a search begun "
        "afresh. Session 30's soak contact was flown on such a plan (slack 0.6-0.97 for 1.2 s)")
    hold_s: float = Field(default=0.5, ge=0, description="the scout flies on this long after the last threat, "
                          "so a threat that comes and goes does not switch planners every period [s]")


class SolverMethod(StrEnum):
    RTI = "rti"        # Gauss-Newton real-time iteration, structured QP (HPIPM)
    IPOPT = "ipopt"    # fully converged interior point on the multiple-shooting NLP (the reference)


class Solver(StrictModel):
    """How the problem is transcribed and solved (kept apart from the problem itself)."""

    method: SolverMethod = SolverMethod.RTI
    max_iterations: int = Field(default=1, ge=1, description="SQP iterations per solve (1: RTI)")
    refine_iterations: int = Field(
        default=1, ge=0, description="extra SQP iterations from the plan just found (same state) while the "
        "plan (its rollout) still needs slack > 1e-4 and the time budget allows; 0: off")
    tolerance: float = Field(default=1e-6, gt=0, description="step/KKT tolerance for 'converged'")
    time_budget_s: float | None = Field(default=None, gt=0, description="default per-solve budget")
    qp_backend: Literal["hpipm", "casadi"] = Field(
        default="hpipm", description="hpipm: HPIPM called directly (one workspace, masked one-sided rows, empty "
        "slots' rows dropped); casadi: casadi's conic('hpipm') interface (the cross-check)")
    qp_mode: Literal["speed_abs", "speed", "balance", "robust"] = "balance"
    blasfeo: Literal["auto", "bundled", "tuned"] = Field(
        default="auto", description="BLASFEO under HPIPM (onboard/planner/blasfeo.py): tuned = the AVX2/FMA "
        "build fetched by `mavp setup blasfeo`; bundled = the casadi wheel's generic one; auto = tuned when "
        "fetched and the CPU has AVX2/FMA. Per process; env MAVP_BLASFEO overrides")
    qp_retry_mode: Literal["speed_abs", "speed", "balance", "robust", "none"] = Field(
        default="robust", description="HPIPM mode of a second attempt when the first QP fails")
    step_fractions: tuple[float, ...] = Field(
        default=(0.5, 0.25), description="ours: globalisation of the RTI step: when the full step's plan is worse "
        "than the shifted previous plan (objective with slack priced in), try these fractions of the input "
        "change, then keep the best plan; (): the full step always (plain RTI)")
    relax_state_bounds: bool = Field(
        default=True, description="when both attempts fail, solve the QP once more without the state bounds "
        "(eq 35): all other constraints are soft, so it is always feasible; a measured state near a bound "
        "(large swing, fast) no longer leaves the vehicle without a plan")
    qp_mu0: float = Field(default=1.0e3, gt=0, description="HPIPM initial barrier")
    qp_refinement_steps: int | None = Field(
        default=0, ge=0, description="direct backend: iterative-refinement steps of HPIPM's corrector in qp_mode "
        "(null: the mode's own, balance 2); 0 saved ~7 % per QP at the same iterations and solution on "
        "closed-loop QPs (the retry mode keeps its own)")
    qp_row_screen: float | None = Field(
        default=1.0, gt=0, description="direct backend: rows (collision, workspace) whose linearised value is "
        "farther than this from its bound at every stage are left out of the QP; the solution is then checked "
        "against them and re-solved with any it breaks, so the step is the full QP's (exact, not a "
        "heuristic); null: every row of the present obstacles")
    qp_tolerance: float = Field(default=1e-6, gt=0, description="HPIPM residual tolerances")
    qp_max_iterations: int = Field(default=50, ge=1)
    qp_inf: float = Field(default=1.0e4, gt=0, description="'infinite' QP bound (moderate for HPIPM)")
    regularisation: float = Field(default=1e-6, ge=0, description="added to the GN Hessian diagonal")
    compile: bool = Field(default=True, description="gcc -O3 compile the linearisation, cached on disk")
    ipopt_max_iterations: int = Field(default=300, ge=1)
    ipopt_print_level: int = Field(default=0, ge=0, le=12)
    ipopt_linear_solver: str = "mumps"


class PlannerConfig(StrictModel):
    """The planner: horizon, time step, weights, bounds, obstacle handling, steering and solver."""

    horizon: int = Field(default=18, ge=2, le=400, description="N stages (article V-A1 chose 18)")
    dt_s: float = Field(default=0.05, gt=0, description="stage length, also the control period")
    nav_scale_from: Literal["start", "horizon"] = Field(
        default="start", description="p_start of eq 28's normaliser |p_goal - p_start|^2: 'start', the position "
        "where the flight for this goal began (ours, how the NMPC meets Table IV); 'horizon', the plan's own "
        "first state each period, the other reading of 'the start position': the terminal pull is then relative "
        "to the distance left and does not fade near the goal. With w_swing = 1 (Table IV's minimal-swing "
        "baseline) only 'horizon' settles on the goal; with 'start' the plan circles it")
    nav_min_distance_m: float = Field(
        default=0.5, gt=0, description="floor of |p_goal - p_start| in eq 28's normaliser (start = goal)")
    nav_height_length_m: float | None = Field(
        default=1.0, gt=0, description="ours: eq 28's height error is divided by at most this length "
        "[m] instead of the task's |p_goal - p_start| (null: the task's, the thesis). On a long task the thesis' "
        "normaliser leaves a height error near the goal nearly unpriced against eq 32's climb input (see "
        "weights.climb_input); this prices it without making climbing cheaper")
    weights: Weights = Weights()
    limits: Limits = Limits()
    workspace: Workspace = Workspace()
    obstacles: Obstacles = Obstacles()
    steering: Steering = Steering()
    deadlock: Deadlock = Deadlock()
    refuge: Refuge = Refuge()
    swing_up: SwingUp = SwingUp()
    scout: Scout = Scout()
    solver: Solver = Solver()

    def replace(self, **changes: object) -> PlannerConfig:
        """A validated copy with top-level fields changed. A section given as a model replaces it whole; one
        given as a dict changes only the keys it names (``replace(limits={"tilt_max_deg": 20})`` keeps the
        other limits as they were), so a scenario's ``planner:`` block lists only what differs."""
        data = self.model_dump()
        for k, v in changes.items():
            if isinstance(v, StrictModel):
                data[k] = v.model_dump()
            elif isinstance(v, dict) and isinstance(data.get(k), dict):
                data[k] = {**data[k], **v}
            else:
                data[k] = v
        return PlannerConfig.model_validate(data)


def load_planner_config(name_or_path: str | Path = DEFAULT_PLANNER) -> PlannerConfig:
    """Load ``configs/planner/NAME.yaml`` or a path; raises :class:`mavp.schema.ConfigError`."""
    path = Path(name_or_path)
    if not path.suffix:
        path = PLANNER_DIR / f"{name_or_path}.yaml"
    return load_yaml(PlannerConfig, path)
