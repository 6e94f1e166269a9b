"""Free loopback ports for tests: bind port 0, read the number, release it.

A link string may also say port 0 directly (`udpin:127.0.0.1:0`); the vehicle then reports
the real port in `MockVehicle.addresses`. These helpers are for the other direction, when a
ground station must listen first and the vehicle sends to it (`udpout`, `tcp`).
"""

from __future__ import annotations

import socket


def free_udp_port(host: str = "127.0.0.1") -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.bind((host, 0))
        return int(sock.getsockname()[1])


def free_tcp_port(host: str = "127.0.0.1") -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind((host, 0))
        return int(sock.getsockname()[1])
