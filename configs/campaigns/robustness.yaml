# Thesis V-C and Appendix K (Fig. 12, K-2, K-3): the simple task with the control/planning step
# dt = 0.05 .. 0.25 s (rate_hz = 1/dt, planner dt_s follows) and, at dt = 0.05 s, an execution lag of
# 0 .. 0.15 s (total: under "mismatch" the axis replaces the preset's 50 ms). One axis at a time.
name: robustness
study: V-C
description: "Robustness to a longer time step and to actuation lag (simple task)."
scenario: simple_task
seeds: 2
combine: one_at_a_time
axes:
  - name: dt_s
    values: [0.05, 0.10, 0.15, 0.20, 0.25]
    sets: [{rate_hz: 20.0}, {rate_hz: 10.0}, {rate_hz: 6.666667}, {rate_hz: 5.0}, {rate_hz: 4.0}]
  - {name: lag_s, path: fidelity.actuation_lag_s, values: [0.0, 0.05, 0.10, 0.15]}
overrides: {duration_s: 25}
variants: [nominal, mismatch]
