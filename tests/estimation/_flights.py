"""Test helper: fly the Section 11-3 experiment through the harness and feed the estimator mocap only."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from onboard import model
from onboard.estimation.config import EstimatorConfig
from onboard.estimation.harness import Flight, NoiseModel, emulate_mocap, simulate, thesis_inputs
from onboard.estimation.vehicle import Estimate, InitialState, VehicleEstimator
from onboard.model.params import default_vehicle


@dataclass
class Run:
    flight: Flight
    estimates: list[Estimate]
    estimator: VehicleEstimator

    @property
    def x(self) -> np.ndarray:
        return np.array([e.x for e in self.estimates])


def fly(config: EstimatorConfig, seed: int = 0, noise: NoiseModel = "all", pos_std_m: float = 3e-3,
        att_std_rad: float = 3e-3, duration_s: float = 8.0, drop_windows_s: tuple = (),
        random_init: bool = True, tamper=None) -> Run:
    veh = default_vehicle()
    rng = np.random.default_rng(seed)
    x0 = model.hover_state((3.0, -3.0, 2.0), (np.radians(20.0), np.radians(20.0)))
    flight = simulate(veh, x0, duration_s, 0.05, thesis_inputs, rng, noise=noise)
    frames = emulate_mocap(flight, rng, pos_std_m=pos_std_m, att_std_rad=att_std_rad,
                           drop_windows_s=drop_windows_s)
    if tamper is not None:
        frames = tamper(frames)
    init = InitialState(rng.normal(0.0, np.sqrt(0.2), model.NX)) if random_init else None
    est = VehicleEstimator(config, veh, initial=init)
    out = []
    for k, t in enumerate(flight.t_s):
        frame = frames[k]
        if frame is not None:
            est.update_mocap(*frame)
        est.record_command(float(t), flight.u[k])
        out.append(est.estimate(float(t)))
    return Run(flight, out, est)
