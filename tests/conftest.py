"""Shared fixtures: a freshly booted ArduPilot SITL per test (skipped without the binaries)."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from sitl_mock.ardupilot_sitl import Sitl, SitlFailed, SitlUnavailable, binary_for, speedup_from_env


def _sitl(kind: str) -> Iterator[str]:
    try:
        sitl = Sitl(kind, binary_for(kind), speedup=speedup_from_env())
        sitl.start()
    except SitlUnavailable as exc:
        pytest.skip(str(exc))
    except SitlFailed as exc:
        pytest.fail(str(exc))
    try:
        yield sitl.connection
        sitl.check()  # a starved firmware is the reason, whatever the test saw
    finally:
        sitl.stop()


@pytest.fixture
def sitl_copter() -> Iterator[str]:
    """`tcp:127.0.0.1:PORT` of an ArduCopter SITL (--model +, -w) that has just started."""
    yield from _sitl("copter")


@pytest.fixture
def sitl_plane() -> Iterator[str]:
    """`tcp:127.0.0.1:PORT` of an ArduPlane SITL (--model plane, -w) that has just started."""
    yield from _sitl("plane")
