"""The simulated airframe with its payload: the one model, integrated finer than any planner.

Truth lives here and nowhere else; the onboard side sees it only through emulated sensors.

Contract used by the autopilot emulation and the bridge loop:

* ``Plant(vehicle, fidelity=None, seed=0, x0=None)``
* ``plant.step(u, dt)``: advance ``dt`` seconds with the input u = [pitch_cmd_rad, roll_cmd_rad,
  climb_rate_cmd_m_s] (ENU convention of the model) held, in RK4 substeps of at most ``max_substep_s``.
* ``plant.x`` (16,) true model state, ``plant.t_s`` simulated time [s]
* ``plant.pos_enu_m``, ``plant.vel_enu_m_s``, ``plant.payload_pos_enu_m``, ``plant.attitude_rad``
  (roll, pitch, yaw) of the airframe, ``plant.on_ground``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from onboard.model import NW, VehicleParams, payload_position, step
from onboard.model.layout import IDX, POS, SWING, SWING_RATE, VEL


@dataclass(frozen=True)
class PlantOptions:
    max_substep_s: float = 0.005
    yaw_rad: float = 0.0


class Plant:
    """Ground-truth simulation of the quadrotor-payload system with a floor at z = 0."""

    def __init__(self, vehicle: VehicleParams, options: PlantOptions | None = None,
                 x0: np.ndarray | None = None) -> None:
        self.vehicle = vehicle
        self.options = options or PlantOptions()
        self._p = vehicle.to_vector()
        self.x = np.zeros(16) if x0 is None else np.asarray(x0, float).copy()
        self.t_s = 0.0
        self.yaw_rad = self.options.yaw_rad
        self._apply_floor()

    # --- truth accessors -------------------------------------------------------------------------
    @property
    def pos_enu_m(self) -> np.ndarray:
        return self.x[POS].copy()

    @property
    def vel_enu_m_s(self) -> np.ndarray:
        return self.x[VEL].copy()

    @property
    def payload_pos_enu_m(self) -> np.ndarray:
        p = payload_position(self.x, self.vehicle)
        p[2] = max(p[2], 0.0)  # a payload below the floor rests on it (slack cable)
        return p

    @property
    def attitude_rad(self) -> tuple[float, float, float]:
        """(roll, pitch, yaw) of the airframe, ENU/FLU convention of the model (pitch > 0 accelerates +x)."""
        from onboard.model import outputs

        o = outputs(self.x, np.zeros(3), self.vehicle)
        return float(o["roll_rad"]), float(o["pitch_rad"]), self.yaw_rad

    @property
    def on_ground(self) -> bool:
        return bool(self.x[IDX["z_q_m"]] <= 1e-3)

    # --- integration -----------------------------------------------------------------------------
    def step(self, u: np.ndarray, dt: float, disturbance: np.ndarray | None = None) -> None:
        n = max(1, int(np.ceil(dt / self.options.max_substep_s - 1e-9)))
        h = dt / n
        w = np.zeros(NW) if disturbance is None else disturbance
        for _ in range(n):
            self.x = step(self.x, u, h, "rk4", self._p, w)
            self._apply_floor()
        self.t_s += dt

    def _apply_floor(self) -> None:
        """Floor contact: the airframe cannot sink below z = 0; a payload that would is lying on the floor,
        so the cable is slack and the swing is held at rest."""
        x = self.x
        if x[IDX["z_q_m"]] <= 0.0:
            x[IDX["z_q_m"]] = 0.0
            x[VEL] = np.where(np.arange(3) == 2, max(x[IDX["vz_q_m_s"]], 0.0), 0.0)
        if x[IDX["z_q_m"]] < self.vehicle.cable_length_m:
            z_l = payload_position(x, self.vehicle)[2]
            if z_l <= 0.0:
                x[SWING] = 0.0
                x[SWING_RATE] = 0.0
