"""Estimator configuration: the cascaded LKF + UKF (Chapter 11) and the people tracker.

Noise covariances are given, like the thesis' Table 11-2, as *variances per reference step*
``dt_ref_s`` (0.05 s, the thesis' control period). For a step of length dt the filters use
``Q * dt / dt_ref_s``: white noise integrated over dt (a random walk in each state), so the filter's
belief does not depend on the mocap rate. Measurement covariances R are per measurement.

The schema's defaults are the thesis' Table 11-2 (``configs/estimator/thesis.yaml`` spells them out);
``configs/estimator/default.yaml`` is the tuning matched to the bench's truth (``mavp bench estimator``, issue 4's
targets; see its comments) and ``configs/estimator/kinematic.yaml``, the same with the positions integrating their
velocities, is the one flown (the onboard process's default).
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

from pydantic import Field, NonNegativeFloat, PositiveFloat

from mavp.schema import CONFIG_DIR, StrictModel, load_yaml
from onboard.estimation.cable import CableEstimateConfig

ESTIMATOR_DIR = CONFIG_DIR / "estimator"

F2 = tuple[float, float]
F4 = tuple[float, float, float, float]
F5 = tuple[float, float, float, float, float]
NonNeg3 = tuple[NonNegativeFloat, NonNegativeFloat, NonNegativeFloat]
Pos3 = tuple[PositiveFloat, PositiveFloat, PositiveFloat]


class InputModelKfConfig(StrictModel):
    """Linear KF on the input-model states x_c (report eq 11-1, Table 11-2 "Linear")."""

    q_attitude_diag: F4 = Field(default=(0.01, 0.01, 0.01, 0.01),
                                description="process variance of [x_th1, x_th2, x_ph1, x_ph2] per dt_ref")
    q_climb_diag: F2 = Field(default=(0.0, 0.0), description="process variance of [x_z1, x_z2] per dt_ref")
    r_attitude_diag: F2 = Field(default=(0.01, 0.01), description="variance of measured [pitch, roll], rad^2")
    p0_diag: tuple[float, float, float, float, float, float] = Field(
        default=(0.2, 0.2, 0.2, 0.2, 0.2, 0.2), description="initial variance of x_c")


class DisturbanceConfig(StrictModel):
    """Offset-free estimation: an external force on the quadrotor f_q = [fx, fy, fz] (ENU, N) appended to
    the UKF state as a random walk and fed into the model as w = [f_q, 0, 0, 0] (wind, rotor wash, a
    mis-trimmed thrust). Off, the model's force is zero and a persistent force biases the velocity."""

    enabled: bool = Field(default=False, description="append f_q (3) to the UKF state (off in the thesis)")
    q_force_diag: NonNeg3 = Field(default=(1.0e-5, 1.0e-5, 1.0e-5),
                                  description="random-walk variance of [fx, fy, fz] per dt_ref, N^2")
    p0_force_diag: Pos3 = Field(default=(4.0e-4, 4.0e-4, 4.0e-4),
                                description="initial (and re-initialisation) variance of f_q, N^2; mean 0")
    max_abs_n: PositiveFloat = Field(default=1.0, description="the estimate is clipped to +-this per axis, N")


class UkfConfig(StrictModel):
    """Unscented KF on the mechanical state x_q = [q, q_dot] (report eq 11-2, Table 11-2 "Unscented"),
    plus the external force on the quadrotor when ``disturbance.enabled``."""

    q_config_diag: F5 = Field(default=(0.1, 0.1, 1.0, 0.1, 0.1),
                              description="process variance of q = [x, y, z, theta_l, phi_l] per dt_ref")
    q_rate_diag: F5 = Field(default=(10.0, 10.0, 1.0, 0.1, 0.1),
                            description="process variance of q_dot per dt_ref")
    r_config_diag: F5 = Field(default=(1e-4, 1e-4, 1e-4, 1e-4, 1e-4),
                              description="variance of measured q, m^2 and rad^2")
    marker_std_m: float | None = Field(
        default=None, gt=0,
        description="if set, R of q is built each frame from this marker noise and the geometry "
                    "(correlated position/angle errors) instead of r_config_diag")
    p0_config_diag: F5 = Field(default=(10.0, 10.0, 10.0, 1.0, 1.0),
                               description="initial variance of q when started from a given state")
    p0_rate_diag: F5 = Field(default=(4.0, 4.0, 4.0, 4.0, 4.0), description="initial variance of q_dot")
    alpha: float = Field(default=0.1, gt=0, le=1, description="Merwe sigma-point spread")
    beta: float = Field(default=2.0, ge=0, description="Merwe prior-knowledge weight (2: Gaussian)")
    kappa: float = Field(default=0.0, description="Merwe secondary scaling (0 or 3 - n)")
    disturbance: DisturbanceConfig = DisturbanceConfig()


class EstimatorConfig(StrictModel):
    """The vehicle estimator: cascade, rejection and health rules."""

    name: str = "thesis-table-11-2"
    lkf: InputModelKfConfig = InputModelKfConfig()
    ukf: UkfConfig = UkfConfig()
    vertical_channel: Literal["predict", "ukf"] = Field(
        default="predict",
        description="'predict': x_z only predicted in the LKF (thesis); 'ukf': x_z joins the UKF state, "
                    "observed through z_q (the vertical force is otherwise unmeasured)")
    dt_ref_s: float = Field(default=0.05, gt=0, description="step the Q diagonals are given for")
    max_step_s: float = Field(default=0.05, gt=0, description="longest single prediction step (substeps)")
    command_latency_s: float = Field(default=0.0, ge=0, description="known command-to-execution delay")
    gate_probability: float = Field(default=0.9999, gt=0, lt=1,
                                    description="chi-square quantile of the NIS outlier gate")
    max_consecutive_rejections: int = Field(
        default=12, ge=1, description="after this many gated frames in a row the filter re-initialises")
    healthy_max_age_s: float = Field(default=0.25, gt=0,
                                     description="unhealthy when the last accepted frame is older")
    healthy_max_pos_std_m: float = Field(default=0.10, gt=0,
                                         description="unhealthy when the position std exceeds this")
    init_rate_var: float = Field(default=1.0, gt=0,
                                 description="q_dot variance when initialised from a first frame")
    cable: CableEstimateConfig = CableEstimateConfig()
    vehicle_body: str = "vehicle"
    payload_body: str = "payload"


class TrackerConfig(StrictModel):
    """Constant-velocity KF per tracked person/obstacle (white-noise acceleration model)."""

    accel_psd_m2_s3: float = Field(default=0.1, gt=0,
                                   description="white-noise acceleration spectral density q, m^2/s^3")
    pos_std_m: float = Field(default=3e-3, gt=0, description="mocap position noise std")
    init_vel_std_m_s: float = Field(default=1.0, gt=0, description="velocity std of a new track")
    coast_after_s: float = Field(default=0.1, gt=0, description="a track without a frame this long coasts")
    delete_after_s: float = Field(default=1.0, gt=0, description="a track without a frame this long is deleted")
    gate_probability: float = Field(default=0.99999, gt=0, lt=1, description="chi-square gate (3 dof)")
    center_offset_enu_m: tuple[float, float, float] = Field(
        default=(0.0, 0.0, 0.0), description="from the tracked body origin to the obstacle centre, ENU")
    ignore_bodies: tuple[str, ...] = ("vehicle", "payload")


def load_estimator_config(name_or_path: str | Path = "default") -> EstimatorConfig:
    """Load ``configs/estimator/NAME.yaml`` (or a path)."""
    path = Path(name_or_path)
    if not path.suffix:
        path = ESTIMATOR_DIR / f"{name_or_path}.yaml"
    return load_yaml(EstimatorConfig, path)
