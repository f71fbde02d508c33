"""Fixtures of the web-page tests: the ground tests' loopback Zenoh peers on free ports."""

from tests.ground.conftest import endpoint, ground_session, hub  # noqa: F401 - pytest fixtures

