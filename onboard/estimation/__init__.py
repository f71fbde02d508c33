"""State estimation from motion capture: the cascaded LKF + UKF of the thesis' Chapter 11 and a
constant-velocity tracker for people and obstacles. Inputs are mocap poses and the commands sent,
never ground truth.

    from onboard.estimation import VehicleEstimator, PeopleTracker, load_estimator_config
    est = VehicleEstimator(load_estimator_config("kinematic"), vehicle)   # the flown tuning
    est.record_command(t, u)                  # every command sent
    est.update_mocap(vehicle_pose, payload)   # every mocap frame (MocapPose, MocapPose | None)
    e = est.estimate(t_now)                   # Estimate: x (16,), named fields, healthy, counters,
                                              # disturbance_n (3,): estimated force on the quadrotor
"""

from onboard.estimation.config import (
    DisturbanceConfig,
    EstimatorConfig,
    InputModelKfConfig,
    TrackerConfig,
    UkfConfig,
    load_estimator_config,
)
from onboard.estimation.measurement import ConfigurationMeasurement, configuration_from_mocap
from onboard.estimation.people import PeopleTracker, TrackerCounters, TrackEstimate
from onboard.estimation.vehicle import (
    Estimate,
    EstimatorCounters,
    EstimatorInputError,
    EstimatorNotReady,
    InitialState,
    VehicleEstimator,
)

__all__ = [
    "ConfigurationMeasurement", "DisturbanceConfig", "Estimate", "EstimatorConfig", "EstimatorCounters",
    "EstimatorInputError", "EstimatorNotReady", "InitialState", "InputModelKfConfig", "PeopleTracker", "TrackEstimate",
    "TrackerConfig", "TrackerCounters", "UkfConfig", "VehicleEstimator", "configuration_from_mocap",
    "load_estimator_config",
]
