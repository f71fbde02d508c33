"""Zenoh TLS (mutual) and the access control shipped in deploy/zenoh/companion-router.json5, on loopback,
with certificates from deploy/tls/make-certs.sh: a session presenting the ground station's certificate
gets a reply from the onboard side's goal queryable; one with the viewer's certificate (same CA) gets
none, and neither does one without a certificate (mTLS)."""

from __future__ import annotations

import json
import shutil
import subprocess
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import pytest

zenoh = pytest.importorskip("zenoh")

from mavp import wire  # noqa: E402
from mavp.zenoh_config import free_tcp_port, peer_config  # noqa: E402

pytestmark = pytest.mark.skipif(shutil.which("openssl") is None, reason="needs the openssl command")
REPO = Path(__file__).resolve().parents[2]
VEHICLE = "mavp1"


MAKE_CERTS = REPO / "deploy" / "tls" / "make-certs.sh"
COMPANION_ROUTER = REPO / "deploy" / "zenoh" / "companion-router.json5"


def make_pki(d: Path) -> Path:
    """The lab PKI from deploy/tls/make-certs.sh: CA, mavp-onboard (SAN 127.0.0.1), mavp-ground, mavp-viewer."""
    subprocess.run(["sh", str(MAKE_CERTS), str(d), "127.0.0.1"], check=True, capture_output=True, timeout=120)
    return d


def shipped_acl() -> dict[str, Any]:
    """deploy/zenoh/companion-router.json5's access_control, less the loopback-interface subject: on the
    companion only local processes arrive on ``lo``, but in this test every session does."""
    text = COMPANION_ROUTER.read_text().replace("<companion-ip>", "127.0.0.1")
    section = json.loads(zenoh.Config.from_json5(text).get_json("access_control"))
    local = {sub["id"] for sub in section["subjects"] if sub.get("interfaces")}
    section["subjects"] = [sub for sub in section["subjects"] if sub["id"] not in local]
    section["policies"] = [p for p in section["policies"] if not set(p["subjects"]) & local]
    return dict(section)


def tls_config(pki: Path, name: str | None, listen: Sequence[str] = (), connect: Sequence[str] = (),
               with_acl: bool = False) -> Any:
    cfg = peer_config(listen=list(listen), connect=list(connect))
    tls: dict[str, Any] = {"root_ca_certificate": str(pki / "ca.pem"), "enable_mtls": True,
                           "verify_name_on_connect": True}
    if name is not None:
        tls.update(listen_certificate=str(pki / f"{name}.pem"), listen_private_key=str(pki / f"{name}.key"),
                   connect_certificate=str(pki / f"{name}.pem"), connect_private_key=str(pki / f"{name}.key"))
    cfg.insert_json5("transport/link/tls", json.dumps(tls))
    if with_acl:
        cfg.insert_json5("access_control", json.dumps(shipped_acl()))
    return cfg


def ask_goal(session: Any, timeout_s: float = 2.0) -> list[Any]:
    goal = wire.GoalRequest(stamp_s=0.0, goal_id=1, pos_enu_m=(1.0, 0.0, 1.0))
    replies: list[Any] = []
    deadline = time.monotonic() + 3.0
    while not replies and time.monotonic() < deadline:   # routes need a moment after the link comes up
        replies = [r for r in session.get(wire.key(VEHICLE, "goal"), payload=wire.encode(goal),
                                          timeout=timeout_s) if r.ok is not None]
        if not replies:
            time.sleep(0.2)
    return replies


def test_only_the_ground_certificate_gets_an_answer_from_the_goal_queryable(tmp_path):
    pki = make_pki(tmp_path)
    port = free_tcp_port()
    endpoint = f"tls/127.0.0.1:{port}"
    onboard = zenoh.open(tls_config(pki, "mavp-onboard", listen=[endpoint], with_acl=True))
    served: list[bytes] = []

    def on_query(query: Any) -> None:
        served.append(bytes(query.payload.to_bytes()) if query.payload is not None else b"")
        query.reply(query.key_expr, wire.encode(wire.Reply(stamp_s=0.0, accepted=True)))

    queryable = onboard.declare_queryable(wire.key(VEHICLE, "goal"), on_query)
    try:
        with zenoh.open(tls_config(pki, "mavp-viewer", connect=[endpoint])) as viewer:   # same CA, not ground
            assert ask_goal(viewer, timeout_s=1.0) == [], "a certificate that is not the ground's was answered"
        assert served == [], "the viewer's goal reached the queryable"

        with zenoh.open(tls_config(pki, "mavp-ground", connect=[endpoint])) as ground:
            replies = ask_goal(ground)
            assert len(replies) == 1
            reply = wire.decode(bytes(replies[0].ok.payload.to_bytes()), wire.Reply)
            assert isinstance(reply, wire.Reply) and reply.accepted
        assert len(served) == 1

        with zenoh.open(tls_config(pki, None, connect=[endpoint])) as anonymous:   # mTLS refuses the link
            assert ask_goal(anonymous, timeout_s=1.0) == []
        assert len(served) == 1
    finally:
        queryable.undeclare()
        onboard.close()


@pytest.mark.parametrize("name", ["companion-router.json5", "ground-router.json5"])
def test_the_shipped_router_configs_are_valid_zenoh_configs_without_multicast(name):
    text = (REPO / "deploy" / "zenoh" / name).read_text().replace("<companion-ip>", "127.0.0.1")
    cfg = zenoh.Config.from_json5(text)      # refuses unknown or misspelled keys
    assert json.loads(cfg.get_json("scouting/multicast/enabled")) is False
    assert json.loads(cfg.get_json("transport/link/tls/enable_mtls")) is True
