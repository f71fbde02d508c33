"""Vehicle parameters: the numbers the one model is built on, loaded from ``configs/vehicles/*.yaml``.

The model takes its parameters as one flat vector ``p`` (so the planner, the estimators and the simulator
can all evaluate the same CasADi function with, e.g., a mis-estimated payload mass). The vector's layout
comes from :data:`PARAM_NAMES`; :meth:`VehicleParams.to_vector` is the only place that packs it.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import numpy as np
from pydantic import Field, field_validator

from mavp.schema import CONFIG_DIR, StrictModel, load_yaml

VEHICLE_DIR = CONFIG_DIR / "vehicles"
DEFAULT_VEHICLE = "bebop2"


class SecondOrderModel(StrictModel):
    """A linear second-order state-space model x' = A x + B u, y = C x (report eq 6-12)."""

    A: tuple[tuple[float, float], tuple[float, float]]
    B: tuple[float, float]
    C: tuple[float, float]

    def matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return np.array(self.A, float), np.array(self.B, float), np.array(self.C, float)

    def poles(self) -> np.ndarray:
        return np.linalg.eigvals(np.array(self.A, float))

    def zero(self) -> float:
        """The transfer function's single zero (C adj(sI - A) B = 0)."""
        (a11, a12), (a21, a22) = self.A
        b1, b2 = self.B
        c1, c2 = self.C
        n1 = c1 * b1 + c2 * b2
        n0 = c1 * (-a22 * b1 + a12 * b2) + c2 * (a21 * b1 - a11 * b2)
        return float(-n0 / n1)

    def dc_gain(self) -> float:
        A, B, C = self.matrices()
        return float(-C @ np.linalg.solve(A, B))

    @field_validator("A")
    @classmethod
    def _stable(cls, a: tuple[tuple[float, float], tuple[float, float]]):
        if np.any(np.real(np.linalg.eigvals(np.array(a, float))) >= 0):
            raise ValueError("input model A must be Hurwitz (all poles in the left half-plane)")
        return a


class VehicleParams(StrictModel):
    """Physical and input-model parameters of one quadrotor-payload vehicle (SI units)."""

    name: str
    mass_quad_kg: float = Field(gt=0)
    mass_payload_kg: float = Field(gt=0)
    cable_length_m: float = Field(gt=0)
    drag_quad_n_s_m: float = Field(ge=0, description="k_Dq, linear drag on the quadrotor, eq 4")
    drag_payload_n_s2_m2: float = Field(ge=0, description="k_Dl, quadratic payload drag, eq 5-6")
    gravity_m_s2: float = Field(default=9.81, gt=0)
    pitch_model: SecondOrderModel
    roll_model: SecondOrderModel
    climb_model: SecondOrderModel
    pitch_model_source: str = ""
    roll_model_source: str = ""
    climb_model_source: str = ""
    climb_drag_compensation: bool = True
    suspension_offset_body_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    payload_marker_offset_m: float = 0.0
    quad_radius_m: float = Field(default=0.15, gt=0)
    payload_radius_m: float = Field(default=0.09, gt=0)

    @property
    def mass_total_kg(self) -> float:
        return self.mass_quad_kg + self.mass_payload_kg

    def to_vector(self) -> np.ndarray:
        """Pack into the model's parameter vector, in :data:`PARAM_NAMES` order."""
        vals: list[float] = [
            self.mass_quad_kg,
            self.mass_payload_kg,
            self.cable_length_m,
            self.drag_quad_n_s_m,
            self.drag_payload_n_s2_m2,
            self.gravity_m_s2,
            1.0 if self.climb_drag_compensation else 0.0,
        ]
        for m in (self.pitch_model, self.roll_model, self.climb_model):
            A, B, C = m.matrices()
            vals += list(A.ravel()) + list(B) + list(C)
        return np.asarray(vals, dtype=float)

    def replace(self, **changes: object) -> VehicleParams:
        """A copy with some fields changed (validated), e.g. for model mismatch in the simulator."""
        data = self.model_dump()
        data.update(changes)
        return VehicleParams.model_validate(data)


def _io_names(prefix: str) -> list[str]:
    return [f"{prefix}_A11", f"{prefix}_A12", f"{prefix}_A21", f"{prefix}_A22",
            f"{prefix}_B1", f"{prefix}_B2", f"{prefix}_C1", f"{prefix}_C2"]


PARAM_NAMES: tuple[str, ...] = (
    "m_q", "m_l", "l", "k_Dq", "k_Dl", "g", "climb_drag_comp",
    *_io_names("pitch"), *_io_names("roll"), *_io_names("climb"),
)
N_PARAMS = len(PARAM_NAMES)
CABLE_LENGTH_INDEX = PARAM_NAMES.index("l")  # where l sits in the parameter vector (changed online)


def load_vehicle(name_or_path: str | Path = DEFAULT_VEHICLE) -> VehicleParams:
    """Load a vehicle by name (``configs/vehicles/NAME.yaml``) or by path."""
    path = Path(name_or_path)
    if not path.suffix:
        path = VEHICLE_DIR / f"{name_or_path}.yaml"
    return load_yaml(VehicleParams, path)


@lru_cache(maxsize=1)
def default_vehicle() -> VehicleParams:
    return load_vehicle(DEFAULT_VEHICLE)
