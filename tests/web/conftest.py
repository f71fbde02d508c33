"""Fixtures of the web-page tests: loopback Zenoh peers on free ports."""

from __future__ import annotations

from collections.abc import Iterator

import pytest
import zenoh

from mavp.zenoh_config import free_tcp_port, peer_config


@pytest.fixture
def endpoint() -> str:
    return f"tcp/127.0.0.1:{free_tcp_port()}"


@pytest.fixture
def hub(endpoint: str) -> Iterator[zenoh.Session]:
    """The session that listens (plays the onboard process and the simulator)."""
    with zenoh.open(peer_config(listen=[endpoint])) as s:
        yield s


@pytest.fixture
def ground_session(endpoint: str, hub: zenoh.Session) -> Iterator[zenoh.Session]:
    with zenoh.open(peer_config(connect=[endpoint])) as s:
        yield s
