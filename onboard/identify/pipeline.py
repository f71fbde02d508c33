"""From an excitation log to a vehicle file: per channel fit, report beside the thesis, write the YAML.

Per channel (pitch, roll, climb rate; report Sections 7-1-2 and 7-1-3) the model is fitted on the
estimation runs by :func:`onboard.identify.fit.fit_output_error` and scored, by the NRMSE fit of its
zero-initial-state simulation, on the estimation and on the validation runs (Table 7-2 "Order 2").
The vehicle file is the base vehicle's with the three input models replaced by balanced realisations
(:func:`onboard.identify.fit.balanced_realisation`) and ``*_model_source`` saying how and when.
"""

from __future__ import annotations

import datetime as dt
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from onboard.identify.data import CHANNELS, FlightData, channel_data
from onboard.identify.fit import (
    IdentificationError,
    SecondOrderTF,
    balanced_realisation,
    fit_output_error,
    segment_fit_percent,
)
from onboard.model.params import SecondOrderModel, VehicleParams

# Table 7-2, order 2, estimation / validation fit [%]
THESIS_FITS: dict[str, tuple[float, float]] = {"pitch": (94.59, 93.81), "roll": (91.09, 89.08),
                                               "climb": (91.38, 91.56)}
CHANNEL_TITLES = {"pitch": "pitch", "roll": "roll", "climb": "vertical velocity"}
MODEL_FIELDS = {"pitch": "pitch_model", "roll": "roll_model", "climb": "climb_model"}


@dataclass(frozen=True)
class ChannelResult:
    channel: str
    model: SecondOrderTF
    est_fit_percent: float
    val_fit_percent: float
    est_spans_s: tuple[tuple[float, float], ...]
    val_spans_s: tuple[tuple[float, float], ...]
    est_samples: int
    val_samples: int
    init: str
    note: str = ""

    def state_space(self) -> SecondOrderModel:
        A, B, C = balanced_realisation(self.model)
        return SecondOrderModel(A=((float(A[0, 0]), float(A[0, 1])), (float(A[1, 0]), float(A[1, 1]))),
                                B=(float(B[0]), float(B[1])), C=(float(C[0]), float(C[1])))

    def summary(self) -> dict[str, Any]:
        zeta, fn = self.model.damping_and_natural_hz()
        return {"channel": self.channel, "est_fit_percent": self.est_fit_percent,
                "val_fit_percent": self.val_fit_percent, "thesis_fit_percent": THESIS_FITS[self.channel],
                "poles": [[p.real, p.imag] for p in self.model.poles()], "zero": self.model.zero(),
                "dc_gain": self.model.dc_gain(), "damping": zeta, "natural_hz": fn,
                "tf": {"b1": self.model.b1, "b0": self.model.b0, "a1": self.model.a1, "a0": self.model.a0},
                "est_spans_s": self.est_spans_s, "val_spans_s": self.val_spans_s,
                "est_samples": self.est_samples, "val_samples": self.val_samples, "init": self.init,
                "note": self.note}


def identify_data(data: FlightData, channels: Sequence[str] = CHANNELS,
                  preroll_s: float = 2.0) -> dict[str, ChannelResult]:
    """Fit and score every requested channel."""
    out: dict[str, ChannelResult] = {}
    for ch in channels:
        if ch not in CHANNELS:
            raise IdentificationError(f"unknown channel {ch!r}; channels: {', '.join(CHANNELS)}")
        cd = channel_data(data, ch, preroll_s)
        fit = fit_output_error(cd.estimation)
        out[ch] = ChannelResult(
            ch, fit.model, fit.fit_percent, segment_fit_percent(fit.model, cd.validation),
            tuple(s.span_s for s in cd.estimation), tuple(s.span_s for s in cd.validation),
            sum(s.t_s.size for s in cd.estimation), sum(s.t_s.size for s in cd.validation), fit.init, cd.note)
    return out


def _pole_text(tf: SecondOrderTF) -> str:
    p = tf.poles()
    if abs(p[0].imag) > 1e-9:
        return f"{p[0].real:.2f} ± {abs(p[0].imag):.2f}i"
    return f"{p[0].real:.2f}, {p[1].real:.2f}"


def format_table(results: dict[str, ChannelResult]) -> str:
    """The fit table, beside the thesis' Table 7-2 (order 2), with poles, zero and DC gain (Table 7-3)."""
    lines = [f"{'channel':<18} {'est fit':>8} {'val fit':>8}   {'thesis est':>10} {'val':>6}   "
             f"{'poles':<18} {'zero':>8} {'DC gain':>8} {'zeta':>6} {'fn Hz':>6}   samples est/val",
             "-" * 124]
    for ch, r in results.items():
        te, tv = THESIS_FITS[ch]
        zeta, fn = r.model.damping_and_natural_hz()
        lines.append(f"{CHANNEL_TITLES[ch]:<18} {r.est_fit_percent:7.2f}% {r.val_fit_percent:7.2f}%   "
                     f"{te:9.2f}% {tv:5.2f}%   {_pole_text(r.model):<18} {r.model.zero():+8.1f} "
                     f"{r.model.dc_gain():8.3f} {zeta:6.3f} {fn:6.2f}   {r.est_samples}/{r.val_samples}"
                     + (f"   ({r.note})" if r.note else ""))
    return "\n".join(lines)


def identified_vehicle(base: VehicleParams, results: dict[str, ChannelResult], name: str,
                       log_name: str, when: dt.datetime | None = None) -> VehicleParams:
    """The base vehicle with the identified input models and their sources."""
    stamp = (when or dt.datetime.now(dt.UTC)).strftime("%Y-%m-%d %H:%M UTC")
    changes: dict[str, Any] = {"name": name}
    for ch, r in results.items():
        field = MODEL_FIELDS[ch]
        changes[field] = r.state_space().model_dump()
        changes[f"{field}_source"] = (
            f"mavp identify {stamp} from {log_name}: output-error fit of (b1 s + b0)/(s^2 + a1 s + a0), "
            f"balanced realisation; fit est {r.est_fit_percent:.2f} % / val {r.val_fit_percent:.2f} %; "
            f"zero {r.model.zero():+.1f}, poles {_pole_text(r.model)}, DC gain {r.model.dc_gain():.3f}")
    return base.replace(**changes)


def write_vehicle_file(vehicle: VehicleParams, path: str | Path, base_name: str, table: str) -> Path:
    """YAML of ``vehicle`` with a header naming its origin; loads with :func:`onboard.model.load_vehicle`."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    header = [f"# {vehicle.name}: physical parameters from the base vehicle '{base_name}',",
              "# input models identified by `mavp identify` (onboard.identify; report Section 6-4-1, 7-1).",
              "# Fits (NRMSE %, MATLAB goodnessOfFit) beside the thesis' Table 7-2:",
              *("#   " + line for line in table.splitlines())]
    body = yaml.safe_dump(vehicle.model_dump(mode="json"), sort_keys=False, default_flow_style=None, width=1000)
    path.write_text("\n".join(header) + "\n" + body)
    return path
