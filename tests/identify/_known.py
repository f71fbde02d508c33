"""A vehicle with a KNOWN input model unlike the Bebop's, and an excitation flight on the simulator."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from pathlib import Path

import yaml

from mavp.zenoh_config import free_tcp_port
from onboard.identify.fit import SecondOrderTF, balanced_realisation
from onboard.model.params import SecondOrderModel, VehicleParams, load_vehicle
from sim_bridge.demo import BridgeProcess, free_udp_port

# poles, zero, DC gain of the true models (the Bebop's, Table 7-3, are -7.34 +/- 4.71i, -8.25 +/- 4.05i,
# -3.54 +/- 3.07i): slower pitch, faster roll, a better damped climb loop
TRUE = {
    "pitch": SecondOrderTF.from_poles_zero([-5.5 + 3.5j, -5.5 - 3.5j], 40.0, 0.95),
    "roll": SecondOrderTF.from_poles_zero([-10.0 + 6.0j, -10.0 - 6.0j], 60.0, 0.90),
    "climb": SecondOrderTF.from_poles_zero([-4.5 + 2.0j, -4.5 - 2.0j], 80.0, 1.0),
}


def state_space(tf: SecondOrderTF) -> dict:
    A, B, C = balanced_realisation(tf)
    return SecondOrderModel(A=(tuple(A[0]), tuple(A[1])), B=tuple(B), C=tuple(C)).model_dump(mode="json")


def known_vehicle(path: Path) -> VehicleParams:
    v = load_vehicle("bebop2").replace(
        name="known", pitch_model=state_space(TRUE["pitch"]), roll_model=state_space(TRUE["roll"]),
        climb_model=state_space(TRUE["climb"]), pitch_model_source="test", roll_model_source="test",
        climb_model_source="test")
    path.write_text(yaml.safe_dump(v.model_dump(mode="json"), sort_keys=False))
    return v


@contextlib.contextmanager
def simulator(tmp: Path, mocap_noise_m: float = 1e-3, mocap_noise_rad: float = 5e-4
              ) -> Iterator[tuple[str, str]]:
    """A lock-step bridge flying the known vehicle; yields (link URI for us, zenoh endpoint).
    The bridge's ground truth is in ``tmp / "truth.json"`` afterwards."""
    vpath = tmp / "known.yaml"
    known_vehicle(vpath)
    zport, uport = free_tcp_port(), free_udp_port()
    cfg = {"vehicle": str(vpath), "start_pos_enu_m": [-0.5, 0.0, 0.0], "zenoh_listen": [f"tcp/127.0.0.1:{zport}"],
           "fidelity": {"mocap": {"position_noise_std_m": mocap_noise_m,
                                  "orientation_noise_std_rad": mocap_noise_rad, "track_obstacles": False}}}
    cpath = tmp / "bridge.yaml"
    cpath.write_text(yaml.safe_dump(cfg))
    with BridgeProcess(["--mavlink", f"udpout:127.0.0.1:{uport}", "--config", str(cpath), "--lockstep",
                        "--quiet", "--truth-out", str(tmp / "truth.json")], tmp / "bridge.log") as proc:
        try:
            yield f"udpin://127.0.0.1:{uport}", f"tcp/127.0.0.1:{zport}"
        finally:
            proc.stop()
