"""sitl_mock: a MAVLink mock vehicle (ArduCopter, PX4 or ArduPlane flavour) that ground stations fly.

Use it in-process (`MockVehicle(...)` as a context manager) or as `python -m sitl_mock`.
"""

from sitl_mock.ports import free_tcp_port, free_udp_port
from sitl_mock.vehicle import DEFAULT_HOME, MockVehicle, Timing

__all__ = ["DEFAULT_HOME", "MockVehicle", "Timing", "free_tcp_port", "free_udp_port"]
