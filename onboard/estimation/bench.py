"""``mavp bench estimator``: the thesis' Table 11-3 experiment, with and without realistic mismatch.

Experiment (report Section 11-3): start at (3, -3, 2) m with theta_l = phi_l = 20 deg, the input
u(t) = [0.175 sin(2 pi 0.2 t), 0.175 cos(2 pi 0.2 t), 0.5 sin(2 pi 0.2 t)] for 15 s, steps and mocap
frames every 0.05 s, marker noise sigma 3e-3 m (and 3e-3 rad on the attitude, the value Table 11-3's
pitch RMSE fits; the text says 3e-3 deg), process noise sigma 0.01 per step (how it enters: see
:mod:`onboard.estimation.harness`, "all" or "rates"), the filter's states initialised from N(0, 0.2)
(variance 0.2). The first 1 s is omitted from the fit, as in the thesis.

Mismatch case: the truth's payload mass +20 %, cable length -5 %, every command executed 10 ms after it
was sent, 5 % of the mocap frames dropped at random; the estimator knows none of this.

Fit: RMSE, and NRMSE as MATLAB goodnessOfFit's 'NRMSE' fit,
``100 * (1 - ||x_ref - x|| / ||x_ref - mean(x_ref)||)`` (100 % perfect, 0 % as good as the mean).
Each figure is the mean over the seeds (seeds 0 .. n-1); ``nrmse_min`` is the worst seed.

``--json FILE`` writes (stable keys)::

    {"schema": "mavp.bench.estimator/1", "nrmse_definition": str, "seeds": int,
     "configs": {name: <EstimatorConfig as a mapping>},
     "cases": {case: {"config": str, "noise": "all"|"rates", "mismatch": bool, "description": str,
                      "rows": {var: {"unit": str, "rmse": float, "nrmse": float, "nrmse_min": float,
                                     "thesis_rmse": float|null, "thesis_nrmse": float|null}},
                      "mean_nis": float, "counters": {name: int}}},
     "timing": {"rate_hz": float, "n": int, "median_ms": float, "p95_ms": float, "max_ms": float},
     "targets": {name: {"threshold": float, "value": float, "pass": bool}}}

``var`` is one of theta_q, phi_q, x_q, y_q, z_q, theta_l, phi_l, vx_q, vy_q, vz_q, theta_l_dot,
phi_l_dot. Case names: ``<config>_<noise>`` and ``<config>_<noise>_mismatch``.
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Annotated, Any

import numpy as np
import typer

from onboard import model
from onboard.estimation.config import EstimatorConfig, load_estimator_config
from onboard.estimation.harness import NoiseModel, emulate_mocap, nrmse_fit, rmse, simulate, thesis_inputs
from onboard.estimation.vehicle import InitialState, VehicleEstimator
from onboard.model.layout import IDX
from onboard.model.params import VehicleParams, default_vehicle

# Table 11-3 (RMSE, NRMSE %), as printed.
THESIS_TABLE_11_3: dict[str, tuple[float, float]] = {
    "theta_q": (2.30e-3, 98.0), "phi_q": (2.40e-3, 97.8),
    "x_q": (2.90e-3, 99.6), "y_q": (2.90e-3, 99.6), "z_q": (1.07e-5, 98.9),
    "theta_l": (2.90e-3, 98.2), "phi_l": (2.90e-3, 98.5),
    "vx_q": (5.52e-2, 93.7), "vy_q": (5.50e-2, 93.2), "vz_q": (2.20e-3, 87.4),
    "theta_l_dot": (1.91e-1, 53.1), "phi_l_dot": (1.21e-1, 79.0),
}
# name -> (state name or attitude, unit)
ROWS: dict[str, tuple[str, str]] = {
    "theta_q": ("pitch", "rad"), "phi_q": ("roll", "rad"),
    "x_q": ("x_q_m", "m"), "y_q": ("y_q_m", "m"), "z_q": ("z_q_m", "m"),
    "theta_l": ("theta_l_rad", "rad"), "phi_l": ("phi_l_rad", "rad"),
    "vx_q": ("vx_q_m_s", "m/s"), "vy_q": ("vy_q_m_s", "m/s"), "vz_q": ("vz_q_m_s", "m/s"),
    "theta_l_dot": ("theta_l_dot_rad_s", "rad/s"), "phi_l_dot": ("phi_l_dot_rad_s", "rad/s"),
}
NRMSE_DEFINITION = "MATLAB goodnessOfFit NRMSE fit: 100*(1 - ||x_ref - x|| / ||x_ref - mean(x_ref)||)"
# Targets of the issue (noise on all states, 20 Hz, default config).
TARGETS_MIN_NRMSE = {"vx_q": 95.0, "vy_q": 95.0, "theta_l_dot": 88.0, "phi_l_dot": 90.0, "vz_q": 75.0,
                     "x_q": 97.0, "y_q": 97.0, "z_q": 97.0, "theta_l": 97.0, "phi_l": 97.0}
MAX_MISMATCH_DROP = 5.0
MAX_MEDIAN_UPDATE_MS = 1.0


@dataclass(frozen=True, slots=True)
class Mismatch:
    payload_mass_scale: float = 1.0
    cable_length_scale: float = 1.0
    latency_s: float = 0.0
    dropout_prob: float = 0.0


REALISTIC = Mismatch(payload_mass_scale=1.2, cable_length_scale=0.95, latency_s=0.01, dropout_prob=0.05)


def run_flight(config: EstimatorConfig, seed: int, noise: NoiseModel = "all",
               mismatch: Mismatch = Mismatch(), vehicle: VehicleParams | None = None,
               duration_s: float = 15.0) -> dict[str, Any]:
    """One Section 11-3 flight: truth, emulated mocap, the estimator fed mocap and commands only."""
    nominal = vehicle or default_vehicle()
    truth_vehicle = nominal.replace(mass_payload_kg=nominal.mass_payload_kg * mismatch.payload_mass_scale,
                                    cable_length_m=nominal.cable_length_m * mismatch.cable_length_scale)
    rng = np.random.default_rng(seed)
    x0 = model.hover_state((3.0, -3.0, 2.0), (np.radians(20.0), np.radians(20.0)))
    flight = simulate(truth_vehicle, x0, duration_s, 0.05, thesis_inputs, rng, noise=noise,
                      latency_s=mismatch.latency_s)
    frames = emulate_mocap(flight, rng, dropout_prob=mismatch.dropout_prob)
    frames[0] = frames[0] or emulate_mocap(flight, rng)[0]  # the filter starts at t = 0
    est = VehicleEstimator(config, nominal, initial=InitialState(rng.normal(0.0, np.sqrt(0.2), model.NX)))
    xs, att, nis = [], [], []
    for k, t in enumerate(flight.t_s):
        frame = frames[k]
        if frame is not None and est.update_mocap(*frame) and t >= 1.0 - 1e-9:
            nis.append(est.nis)
        est.record_command(float(t), flight.u[k])
        e = est.estimate(float(t))
        xs.append(e.x)
        att.append((e.pitch_rad, e.roll_rad))
    X, A = np.array(xs), np.array(att)
    m = flight.t_s >= 1.0 - 1e-9
    rows: dict[str, tuple[float, float]] = {}
    for row, (name, _) in ROWS.items():
        if name in ("pitch", "roll"):
            j = 0 if name == "pitch" else 1
            ref = (flight.pitch_rad, flight.roll_rad)[j][m]
            val = A[m, j]
        else:
            ref, val = flight.x[m, IDX[name]], X[m, IDX[name]]
        rows[row] = (rmse(ref, val), nrmse_fit(ref, val))
    return {"rows": rows, "mean_nis": float(np.mean(nis)) if nis else float("nan"),
            "counters": est.counters}


def run_case(config: EstimatorConfig, seeds: int, noise: NoiseModel, mismatch: Mismatch) -> dict[str, Any]:
    runs = [run_flight(config, s, noise, mismatch) for s in range(seeds)]
    rows = {}
    for row, (_, unit) in ROWS.items():
        r = np.array([run["rows"][row] for run in runs])
        th = THESIS_TABLE_11_3[row]
        rows[row] = {"unit": unit, "rmse": float(r[:, 0].mean()), "nrmse": float(r[:, 1].mean()),
                     "nrmse_min": float(r[:, 1].min()), "thesis_rmse": th[0], "thesis_nrmse": th[1]}
    counters: dict[str, int] = {}
    for run in runs:
        for k, v in asdict(run["counters"]).items():
            counters[k] = counters.get(k, 0) + int(v)
    return {"rows": rows, "mean_nis": float(np.nanmean([r["mean_nis"] for r in runs])), "counters": counters}


def time_updates(config: EstimatorConfig, rate_hz: float = 120.0, duration_s: float = 5.0,
                 seed: int = 0) -> dict[str, float]:
    """Wall time of one mocap update plus the estimate read-out, mocap at ``rate_hz``, 20 Hz commands."""
    veh = default_vehicle()
    rng = np.random.default_rng(seed)
    dt = 1.0 / rate_hz
    x0 = model.hover_state((0.0, 0.0, 1.0), (np.radians(10.0), np.radians(-10.0)))
    flight = simulate(veh, x0, duration_s, dt, thesis_inputs, rng, noise="rates", sigma=0.002,
                      substep_s=dt)
    frames = emulate_mocap(flight, rng)
    est = VehicleEstimator(config, veh)
    ms: list[float] = []
    next_cmd = 0.0
    for k, t in enumerate(flight.t_s):
        if t >= next_cmd - 1e-9:
            est.record_command(float(t), flight.u[k])
            next_cmd += 0.05
        frame = frames[k]
        if frame is None:
            continue
        t0 = time.perf_counter()
        est.update_mocap(*frame)
        est.estimate(float(t))
        ms.append((time.perf_counter() - t0) * 1e3)
    a = np.array(ms[10:])
    return {"rate_hz": rate_hz, "n": int(a.size), "median_ms": float(np.median(a)),
            "p95_ms": float(np.percentile(a, 95)), "max_ms": float(a.max())}


def _fmt(v: float) -> str:
    return f"{v:.2e}"


def _print_case(name: str, case: dict[str, Any]) -> None:
    print(f"\n{name}: {case['description']}")
    print(f"  {'variable':<12} {'RMSE':>9} {'NRMSE %':>8} {'min %':>7}   {'Table 11-3 RMSE':>15} {'NRMSE %':>8}")
    for row, r in case["rows"].items():
        print(f"  {row:<12} {_fmt(r['rmse']):>9} {r['nrmse']:8.1f} {r['nrmse_min']:7.1f}   "
              f"{_fmt(r['thesis_rmse']):>15} {r['thesis_nrmse']:8.1f}")
    print(f"  mean NIS (5 dof, expect ~5 when matched): {case['mean_nis']:.2f}; counters: "
          + ", ".join(f"{k}={v}" for k, v in case["counters"].items() if v))


CONFIG_HELP = ("estimator config under test (configs/estimator/NAME.yaml; default: the one matched to this bench's "
               "truth, issue 4's targets; the flown one is kinematic)")


def bench_estimator(
    json_path: Annotated[Path | None, typer.Option("--json", help="write the results as JSON (stable keys)")] = None,
    seeds: Annotated[int, typer.Option(help="seeds per case (thesis: 10)")] = 10,
    config: Annotated[str, typer.Option(help=CONFIG_HELP)] = "default",
    baseline: Annotated[str, typer.Option(help="baseline config (Table 11-2)")] = "thesis",
    timing_rate_hz: Annotated[float, typer.Option(help="mocap rate of the per-update timing")] = 120.0,
) -> None:
    """Table 11-3 beside the thesis, for the baseline (Table 11-2) and the config under test, two process-noise
    readings, with and without realistic mismatch; plus the per-update time at ``timing_rate_hz``."""
    cfgs = {"thesis" if baseline == "thesis" else baseline: load_estimator_config(baseline),
            config: load_estimator_config(config)}
    plan: list[tuple[str, str, NoiseModel, bool]] = []
    for noise in ("all", "rates"):
        plan.append((baseline, baseline, noise, False))
        plan.append((config, config, noise, False))
        plan.append((config, config, noise, True))
    cases: dict[str, Any] = {}
    for label, cname, noise, mis in plan:
        name = f"{label}_{noise}" + ("_mismatch" if mis else "")
        if name in cases:
            continue
        case = run_case(cfgs[cname], seeds, noise, REALISTIC if mis else Mismatch())
        noise_txt = ("noise on all 16 states" if noise == "all"
                     else "noise on input-model states and velocities only")
        case.update(config=cname, noise=noise, mismatch=mis,
                    description=f"config '{cname}', {noise_txt} (sigma 0.01 per 0.05 s step)"
                    + (", mismatch: payload +20 %, cable -5 %, 10 ms latency, 5 % dropouts" if mis else ""))
        cases[name] = case
        _print_case(name, case)
    timing = time_updates(cfgs[config], rate_hz=timing_rate_hz)
    print(f"\nper-update time at {timing_rate_hz:.0f} Hz (update_mocap + estimate, config '{config}'): "
          f"median {timing['median_ms']:.3f} ms, p95 {timing['p95_ms']:.3f} ms, max {timing['max_ms']:.3f} ms"
          f" over {timing['n']} frames")
    targets: dict[str, dict[str, Any]] = {}
    base, mism = cases[f"{config}_all"]["rows"], cases[f"{config}_all_mismatch"]["rows"]
    for row, thr in TARGETS_MIN_NRMSE.items():
        targets[f"nrmse_{row}"] = {"threshold": thr, "value": base[row]["nrmse"],
                                   "pass": base[row]["nrmse"] >= thr}
    for row in TARGETS_MIN_NRMSE:
        drop = base[row]["nrmse"] - mism[row]["nrmse"]
        targets[f"mismatch_drop_{row}"] = {"threshold": MAX_MISMATCH_DROP, "value": drop,
                                           "pass": drop <= MAX_MISMATCH_DROP}
    targets["median_update_ms"] = {"threshold": MAX_MEDIAN_UPDATE_MS, "value": timing["median_ms"],
                                   "pass": timing["median_ms"] <= MAX_MEDIAN_UPDATE_MS}
    failed = [k for k, v in targets.items() if not v["pass"]]
    print("targets: " + ("all met" if not failed else "NOT met: " + ", ".join(failed)))
    if json_path is not None:
        out = {"schema": "mavp.bench.estimator/1", "nrmse_definition": NRMSE_DEFINITION, "seeds": seeds,
               "configs": {k: v.model_dump(mode="json") for k, v in cfgs.items()},
               "cases": cases, "timing": timing, "targets": targets}
        Path(json_path).write_text(json.dumps(out, indent=2))
        print(f"wrote {json_path}")
