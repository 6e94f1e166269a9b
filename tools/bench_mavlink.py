"""Benchmark the ground-station MAVLink layer over loopback UDP.

    python tools/bench_mavlink.py [--sizes 100,500] [--appends 10,100,500] [--repeat 3]

Measures, against the mock vehicle (both flavours) and MAVSDK's MissionRawServer:
- mission upload and download throughput (items/s, median of --repeat runs), and the cost
  of the read-back verification;
- the latency of appending one waypoint to a mission of n items, which the closed loop
  pays at every cell: ArduPilot's partial write (constant) against PX4's full re-upload
  (grows with n);
- the COMMAND_LONG round trip (REQUEST_MESSAGE -> COMMAND_ACK), median and 95th percentile.
Loopback has no loss and ~no latency, so these are the layer's own costs (Python, pymavlink,
the reader thread), an upper bound on what a radio link allows.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from sitl_mock import MockVehicle, free_udp_port
from uavmon.mavlink import Vehicle
from uavmon.mavlink.wire import mavlink
from uavmon.mission.items import CMD_NAV_WAYPOINT, MissionItem, encode_deg


def waypoints(n: int, home: tuple[float, float, float]) -> list[MissionItem]:
    return [MissionItem(i, 6, CMD_NAV_WAYPOINT, param1=1.0, x=encode_deg(home[0] + 1e-5 * i),
                        y=encode_deg(home[1] + 1e-5 * (i % 7)), z=50.0) for i in range(n)]


def timed(action) -> float:
    start = time.perf_counter()
    action()
    return time.perf_counter() - start


def median_time(action, repeat: int) -> float:
    return statistics.median(timed(action) for _ in range(repeat))


def bench_transfers(vehicle: Vehicle, home, sizes: list[int], repeat: int, label: str) -> None:
    for n in sizes:
        items = waypoints(n, home)
        up = median_time(lambda items=items: vehicle.upload_mission(items), repeat)
        down = median_time(lambda: vehicle.download_mission(), repeat)
        verify = median_time(lambda items=items: vehicle.missions.verify(items), repeat)
        print(f"{label:<22} {n:>5} items   upload {n / up:8.0f} items/s ({up * 1000:7.1f} ms)   "
              f"download {n / down:8.0f} items/s ({down * 1000:7.1f} ms)   verify {verify * 1000:7.1f} ms")


def bench_appends(vehicle: Vehicle, home, sizes: list[int], repeat: int, label: str) -> None:
    for n in sizes:
        vehicle.upload_mission(waypoints(n, home))
        extra = waypoints(n + repeat, home)[n:]
        times = [timed(lambda item=item: vehicle.append_mission([item])) for item in extra]
        how = "partial write" if vehicle.flavour.partial_writes else "full re-upload"
        print(f"{label:<22} append 1 to {n:>4} items: {statistics.median(times) * 1000:7.1f} ms ({how})")


def bench_commands(vehicle: Vehicle, count: int, label: str) -> None:
    times = sorted(timed(lambda: vehicle.commands.long(mavlink.MAV_CMD_REQUEST_MESSAGE,
                                                       [float(mavlink.MAVLINK_MSG_ID_HOME_POSITION)]))
                   for _ in range(count))
    p95 = times[int(0.95 * (len(times) - 1))]
    print(f"{label:<22} COMMAND_LONG round trip: median {statistics.median(times) * 1000:.2f} ms, "
          f"p95 {p95 * 1000:.2f} ms ({count} commands)")


def run_mock(flavour: str, args) -> None:
    with MockVehicle(links=["udpin:127.0.0.1:0"], autopilot=flavour, speedup=1.0, prearm_s=0.0) as mock, \
            Vehicle.connect(f"udpout:127.0.0.1:{mock.port()}", timeout_s=10) as vehicle:
        label = f"mock {flavour}"
        bench_transfers(vehicle, mock.home, args.sizes, args.repeat, label)
        bench_appends(vehicle, mock.home, args.appends, args.repeat, label)
        bench_commands(vehicle, 50, label)


def run_mavsdk(args) -> None:
    from sitl_mock.mavsdk_autopilot import MavsdkAutopilot

    port = free_udp_port()
    server = MavsdkAutopilot(port)
    try:
        with Vehicle.connect(f"udpin:127.0.0.1:{port}", timeout_s=10) as vehicle:
            bench_transfers(vehicle, (0.29, 36.9, 0.0), args.sizes, args.repeat, "MAVSDK server")
    finally:
        server.close()


def int_list(text: str) -> list[int]:
    return [int(part) for part in text.split(",") if part]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sizes", type=int_list, default=[100, 500])
    parser.add_argument("--appends", type=int_list, default=[10, 100, 500])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    for flavour in ("ardupilot", "px4"):
        run_mock(flavour, args)
    run_mavsdk(args)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
