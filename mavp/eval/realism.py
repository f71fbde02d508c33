"""The two plants every campaign flies (issue 6, "realism"): the planner's own model, and a mismatched one.

* ``nominal``: the scenario's own fidelity (normally every effect off: the plant is the planner's model,
  integrated finer: RK4 in 5 ms substeps against the planner's RK2 at Δt; the thesis' simulation setting).
* ``mismatch``: per run (seeded, independent of the scenario's other draws) the plant gets
  payload mass x (1 +- 0.20) and cable length x (1 +- 0.05), each sign drawn at random (the full error, never
  a small one), a 50 ms pure actuation lag, mocap noise (3 mm per axis, 3 mrad; thesis Section 6-4-2) with
  2 % whole-frame dropouts and 5 ms latency, and a light wind: 0.3 m/s mean in a random horizontal direction
  plus 0.2 m/s (std) Ornstein-Uhlenbeck gusts (tau 2 s). Scenario fidelity keys that the preset does not
  set are kept; axes applied after the variant (e.g. a lag sweep) override it.

  The onboard process is told the nominal lag (``onboard.actuation_lag_s`` = 50 ms: a delay an operator
  measures once, e.g. with ``mavp identify``), never the mass, cable or wind errors: it meets those through
  its estimator (the external-force states) and feedback alone. A scenario's own ``onboard.actuation_lag_s``
  wins.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from mavp.sim.scenario import Scenario

MASS_ERROR = 0.20
CABLE_ERROR = 0.05
LAG_S = 0.05
WIND_MEAN_M_S = 0.3
WIND_GUST_STD_M_S = 0.2
MOCAP = {"position_noise_std_m": 3.0e-3, "orientation_noise_std_rad": 3.0e-3, "dropout_probability": 0.02,
         "latency_s": 0.005}
VARIANTS = ("nominal", "mismatch")


def mismatch_fidelity(seed: int) -> dict[str, Any]:
    """The mismatch preset's FidelityConfig fields for one seed."""
    rng = np.random.default_rng([seed, 99])
    sm, sl = rng.choice([-1.0, 1.0], 2)
    heading = rng.uniform(-math.pi, math.pi)
    return {
        "payload_mass_scale": 1.0 + sm * MASS_ERROR,
        "cable_length_scale": 1.0 + sl * CABLE_ERROR,
        "actuation_lag_s": LAG_S,
        "wind_mean_enu_m_s": [WIND_MEAN_M_S * math.cos(heading), WIND_MEAN_M_S * math.sin(heading), 0.0],
        "wind_gust_std_m_s": WIND_GUST_STD_M_S,
        "wind_gust_tau_s": 2.0,
        "mocap": dict(MOCAP),
    }


def apply_variant(sc: Scenario, variant: str, seed: int) -> Scenario:
    if variant == "nominal":
        return sc
    if variant != "mismatch":
        raise ValueError(f"unknown variant {variant!r}; known: {VARIANTS}")
    fid = sc.fidelity.model_dump(mode="json")
    preset = mismatch_fidelity(seed)
    mocap = {**fid.get("mocap", {}), **preset.pop("mocap")}
    data = sc.model_dump(mode="json", exclude_none=True)
    data["fidelity"] = {**fid, **preset, "mocap": mocap}
    data["onboard"] = {"actuation_lag_s": LAG_S, **data.get("onboard", {})}
    return Scenario.model_validate(data)
