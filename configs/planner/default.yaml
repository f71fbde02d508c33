# Default NMPC planner (Potdar 2018, article III; numbers from Table II/III and Section V unless noted).
# Schema: onboard/planner/config.py (PlannerConfig); unknown keys are refused with the legal ones listed.
horizon: 18                 # N stages (article V-A1 chose 18)
dt_s: 0.05                  # stage length = control period [s] (Section V)
nav_scale_from: start       # p_start of eq 28's normaliser: where the flight for this goal began; horizon: the
                            # plan's first state each period (with w_swing = 1 only that one settles on the goal)
nav_min_distance_m: 0.5     # floor of |p_goal - p_start| in eq 28's normaliser (ours: start = goal is legal)
nav_height_length_m: 1.0    # ours: eq 28's height error over at most this length [m] (null: the task's, the
                            # thesis); 1.0 flies out a height error near the end of a long task without making a
                            # climb cheaper (tests/planner/test_height_error.py; the default since session 19)
weights:                    # Table III
  navigation: 1.0           # w_nav, terminal only (eq 28)
  inputs: 0.01              # w_in (eq 32)
  climb_input: null         # ours, opt-in: w_in of the climb-rate command alone (null: inputs, the thesis' I_3); 0.001
                            # flies out a height error near the end of a long task (eq 28 / task length^2 prices
                            # it at almost nothing): Table IV's slalom 7.59 -> 5.62 s mismatched, 5.33 -> 5.55 s
                            # nominal (README)
  potential_field: 1.2      # w_pf (eq 29)
  swing: 0.001              # w_swing (eq 33); 1.0 is the "minimal swing" baseline of Table IV
  steering: 0.05            # w_steer (eq 31), used only when steering.enabled
  slack: 1.0e4              # Table III (Table 10-1 says 1e5; SEED-NOTES erratum 6)
  wall_slack: 1.0           # the thesis' single price; ours: > 1 makes the workspace slacks dearer (walls are
                            # physical, beta_o a buffer). At 10, 8 movers on the mismatched plant (4 seeds): 3 of 4
                            # runs touched a mover against 1 of 4, so it stays 1
  wall_field: 0.0           # ours: side-wall field while a person is about, e.g. 0.5 in a crowd (soak); 0 = off
  navigation_stage: 0.0     # eq 28 as a stage cost too: off in the thesis' NMPC (pre-generated baseline uses it)
limits:
  tilt_max_deg: 15.0        # |pitch|, |roll| commands (Table II); 20 for the window pass (VI-A)
  climb_rate_max_m_s: 1.0   # |climb-rate command| (Table II)
  swing_angle_max_deg: 60.0 # not in the thesis: generous, catches a diverging plan only
  swing_rate_max_rad_s: 8.0 # not in the thesis: likewise
  speed_max_m_s: 4.0        # not in the thesis: per axis; terminal speed at 15 deg tilt is 4.8 m/s
  disturbance_max_n: 0.5    # ours: the estimator's external-force estimate enters the model clipped to this
workspace:                  # Section IV-B: 6.0 x 3.0 x 2.6 m, origin at the floor centre, ENU [m]
  min_enu_m: [-3.0, -1.5, 0.0]
  max_enu_m: [3.0, 1.5, 2.6]
  body_margin: false        # ours: true shrinks the box by each body's radius (quadrotor 0.15 m, payload 0.09 m);
                            # off: in this 3 m wide room it slowed the head-on swap from 4.5 s to 7-9 s
  wall_field_m: 0.4         # ours: reach of weights.wall_field from the side walls (x, y) [m]
  tracking_margin_m: 0.10   # ours: plans keep 10 cm off the walls, floor and ceiling: the potential field pushes a
                            # plan onto a bound, and riding it left no room for tracking error (crossing
                            # scenario: a workspace breach at the 2.6 m ceiling at 0; session 11: at 0.05, two
                            # head-on runs on the mismatched plant swung 0.7 and 2.8 cm past a side wall while
                            # passing the person along it, none of 8 at 0.10). Physical violations: without it
  swing_envelope: true      # ours: the plan's last state keeps the payload's free-swing reach inside the side walls
                            # (a terminal set); head-on N = 14, 4 seeds x steering off/on x both plants: 6 of 16 runs
                            # breached without it, 1 with it. false: the thesis
obstacles:
  slots: 8                  # fixed slot count: the problem never changes shape (V-A2 used up to 8)
  detection_range_m: 3.5    # Table II
  buffer_m: 0.2             # beta_o (> quadrotor radius 0.15 m, payload 0.089 m; vehicles/bebop2.yaml)
  person_buffer_m: null     # ours: beta_o for people (kind person/moving), e.g. 0.35; null: buffer_m (thesis)
  static_buffer_m: null     # ours: beta_o for static structure (kind static); null: buffer_m
  expanded_buffer_m: 1.0    # beta_e of the potential field ellipsoid S_e
  static_expanded_buffer_m: 0.3 # ours: beta_e for static structure (the thesis gives beta_e = 1.0 for people only,
                            # VI-B); with 1.0 the field of a pole, a bar or a frame is a basin the plan stops in
                            # (window: 0 of 6 passes; slalom 9.3 s); null: expanded_buffer_m
  cable_buffer_m: 0.0       # the cable has negligible cross-section (II-D.3)
  planar_field: true        # ours: an obstacle spanning the room's height (a person) repels horizontally only;
                            # eq 29's vertical gradient drove plans onto the ceiling / the payload onto the floor
  reflect_at_walls: true    # ours: predictions reflect at the walls (people stay in the room); false: thesis
  moving_growth_m_s: 0.0    # ours, off: a moving person's S_o widening per second of prediction (e.g. 0.6; stage 0
  moving_growth_cap_m: 0.3  # unchanged) up to this; at 0.6/0.3 no fewer soak contacts, a bench collision IPOPT avoids
  closing_field_cap_m: 0.0  # ours, off: a person's S_e widens by v_c^2 / (2 g tan tilt_max), v_c the
  closing_collision_cap_m: 0.0 # measured closing speed, up to this [m]; the same for S_o; no gain (docs/evaluation.md)
  moving_speed_m_s: 0.05    # ... "moving": faster than this
steering:
  enabled: false            # used only in V-A1; n_d = 8 there
  directions: 8
  range_m: 3.5
  speed_eps_m_s: 0.1        # smoothing of the velocity heading at v = 0 (ours)
refuge:                     # ours: when a person walks at the vehicle, steer for the roomiest reachable spot
  enabled: true             # (onboard/planner/refuge.py); false: the thesis (README)
  lookahead_s: 3.0          # people predicted this far ahead [s] (the NMPC sees 0.9 s)
  threat_m: 0.5             # a person whose predicted S_o comes this near the vehicle held still is a threat [m]
  min_speed_m_s: 0.2        # slower people are no threat
  grid_m: 0.25              # candidate refuges every 0.25 m ...
  wall_margin_m: 0.4        # ... at least 0.4 m off the side walls
  speed_m_s: 1.0            # the assumed flight speed to a refuge [m/s]
  enough_m: 0.4             # clearance beyond this counts no more: then the refuge nearest the goal
  switch_gain_m: 0.1        # a new refuge must keep 0.1 m more clearance than the current one
  field_scale: 0.1          # w_pf x this while flying to a refuge: the person's field pushed a cornered vehicle
                            # into the walls and held it there (1: off) ...
  field_scale_wall_m: null  # ... wherever it flies one; 0.6: only within 0.6 m of a side wall (more room to two
                            # people in the open, but 1 cm wall exits among movers and in the head-on swap;
                            # people.yaml's since session 32, where the scout is off and the refuge flies every threat)
deadlock:                   # ours: break a symmetric stall (an obstacle exactly on the line to the goal)
  enabled: true
  speed_m_s: 0.2            # stalled: horizontal speed below this ...
  progress_m: 0.1           # ... the plan ends < this much closer to the goal than it starts ...
  goal_distance_m: 0.4      # ... the goal is farther than this ...
  cycles: 6                 # ... for this many periods: then one warm start tilting sideways
  tilt_deg: 4.0             # (towards the nearer free gap: onboard/planner/stall.py)
  min_gap_m: 0.1            # the narrowest clear stretch that counts as a gap
  detour_s: 3.0             # then steer for that gap's middle (not the goal) for up to 3 s ...
  detour_reach_m: 0.5       # ... or until this close to it (0 s: the sideways warm start alone); 0.2 slowed
                            # the slalom (a plan that ends at the gap brakes for it): 6.1 s against 5.25
                            # (python -m tools.static_task slalom_task)
  detour_field_scale: 0.1   # w_pf x this during a detour (eq 37 unchanged): the field's basin held the plan back
  detour_stage_weight: 0.5  # weights.navigation_stage during a detour: with eq 28 terminal only, the plan put off leaving
  detour_static_speed_m_s: 0.05 # detours only round static structure (kind static) slower than this, never a person
  detour_ahead_m: 1.5       # detour at once through a gate (one side closed) whose S_o the line to the goal enters this close
  detour_ahead_veer_m: 0.05 # ... unless the last plan already veers this far to the gap's side
swing_up:                   # ours: pump the payload's swing sideways while short of structure only a swung load
  enabled: true             # clears (the high bar): at N = 18 a plan from a hover does not find the swing, stops
  range_m: 1.5              # the obstacle's centre at most this far ahead along the line to the goal
  offset_m: 0.5             # the goal's sideways offset, against the payload's sideways swing rate
scout:                      # ours: while a person walks at the vehicle (the refuge's threat test), fly a 4.5 s
  enabled: true             # plan searched from several starts on coarse stages (onboard/planner/scout.py);
                            # false: the refuge instead
  horizon: 30               # coarse stages ...
  dt_s: 0.15                # ... of 0.15 s: 4.5 s ahead (20 stages, 3 s, until session 29: docs/evaluation.md)
  starts: 9                 # the previous plan shifted, and 8 guesses tilting at the limit (every 45 deg) ...
  guess_tilt_s: 1.5         # ... for 1.5 s, then level
  iterations: 5             # Gauss-Newton SQP iterations a start
  guesses_per_period: 1     # tilt guesses tried each period, in turn (all of them when the search begins)
  hold_s: 0.5               # flies on this long after the last threat [s]
  refresh_slack: null       # ours, off: a warm search whose best plan needs more slack than this tries every guess
solver:
  method: rti               # Gauss-Newton RTI on a structured QP (HPIPM); "ipopt" is the reference
  max_iterations: 1         # SQP iterations per control period (1: real-time iteration)
  refine_iterations: 1      # one more SQP iteration when the RTI plan still needs slack > 1e-4 (planning violation)
  tolerance: 1.0e-6
  time_budget_s: null       # per-solve budget [s]; null: none
  qp_backend: hpipm         # HPIPM called directly (onboard/planner/hpipm.py); "casadi": casadi's conic interface
  qp_mode: balance          # HPIPM mode: ~10 IPM iterations, at most ~18 on 27 hard 8-person QPs (speed: 12, up to 61)
  qp_retry_mode: robust     # a failed QP is retried once in this mode before the solve counts as failed
  step_fractions: [0.5, 0.25] # ours: a full RTI step worse than the shifted previous plan is shortened (merit:
                            # the objective, slack priced in); []: plain RTI (slalom: period-2 oscillation)
  relax_state_bounds: true  # ours: then once more without the state bounds (always feasible: all else is soft);
                            # a 50 deg swing at 4 rad/s cannot be stopped before 60 deg -> 'planner failed 5x'
  qp_mu0: 1.0e3             # initial barrier: fewest iterations of 1e1..1e5 on the same 27 QPs (direct backend)
  qp_refinement_steps: 0    # HPIPM corrector refinement steps in qp_mode (null: the mode's, balance 2): ~7 % per QP
  qp_row_screen: 1.0        # rows this far from their bound at every stage leave the QP, the step is checked
                            # against them (re-solved with any it breaks: exact); null: all rows
  qp_tolerance: 1.0e-6
  qp_max_iterations: 50
  qp_inf: 1.0e4             # moderate "infinite" bound (HPIPM stalls on 1e9-sized ones)
  regularisation: 1.0e-6
  compile: true             # gcc -O3 the linearisation (~5 s once), cached under $MAVP_CACHE_DIR or ~/.cache/mavp
  ipopt_max_iterations: 300
  ipopt_print_level: 0
  ipopt_linear_solver: mumps
