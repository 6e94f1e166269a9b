"""Shared fixtures: the mock vehicle as its own process, and a freshly booted ArduPilot SITL per
test (skipped without the binaries). Helpers the tests import live in `tests/processes.py`
(child processes and their output) and `sitl_mock/ardupilot_sitl.py` (SITL)."""

from __future__ import annotations

from collections.abc import Callable, Iterator

import pytest
from pymavlink import mavutil

from sitl_mock import free_udp_port
from sitl_mock.ardupilot_sitl import Sitl, SitlFailed, SitlUnavailable, binary_for, speedup_from_env
from sitl_mock.lossy_proxy import LossyProxy
from tests.processes import MockProcess


def _sitl(kind: str, *extra_args: str) -> Iterator[str]:
    try:
        sitl = Sitl(kind, binary_for(kind), speedup=speedup_from_env(), extra_args=extra_args)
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


@pytest.fixture
def sitl_copter_over_radio() -> Iterator[tuple[LossyProxy, int]]:
    """An ArduCopter SITL whose SERIAL1 talks UDP, through a `LossyProxy`, to a ground station's
    `udpin` port: (the proxy, that port). SERIAL0 is held open: SITL boots once it is connected."""
    gcs_port = free_udp_port()
    with LossyProxy(("127.0.0.1", gcs_port)) as radio:
        for connection in _sitl("copter", "--serial1", f"udpclient:127.0.0.1:{radio.port}"):
            boot = mavutil.mavlink_connection(connection, source_system=250, retries=10)
            try:
                yield radio, gcs_port
            finally:
                boot.close()


@pytest.fixture
def mock_process() -> Iterator[Callable[..., MockProcess]]:
    """Start `python -m sitl_mock ARGS` as a user does, as many as the test needs (a vehicle
    restarted is a second one); every one still running is stopped after the test."""
    started: list[MockProcess] = []

    def start(*args: str) -> MockProcess:
        started.append(MockProcess(*args))
        return started[-1]

    yield start
    for mock in started:
        mock.kill()
