"""Benchmarks of the mock vehicle: mission upload throughput, telemetry under speedup, kinematics.

    python tools/bench_mock.py            # everything (about a minute on 2 cores)
    python tools/bench_mock.py --quick    # fewer repeats and speedups

1. Upload throughput (items/s) of 100, 500 and the item limit (ArduPilot 650, PX4 1000) from a
   plain pymavlink client and from MAVSDK, to the same mock, median of the repeats.
2. Telemetry: for rising speedups, the rate GLOBAL_POSITION_INT (5 Hz) and ATTITUDE (15 Hz)
   arrive at per *simulated* second (counted against their own time_boot_ms), and the highest
   speedup at which both still arrive at >= 95 % of nominal. Above it the per-stream wall cap
   (Timing.max_stream_hz) degrades the simulated rate on purpose.
3. Kinematics: simulated time flown per CPU second for a 70-hour mission (closed-form legs).
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from sitl_mock import MockVehicle, Timing, free_udp_port
from sitl_mock.flavour import FLAVOURS
from sitl_mock.flight import Flight, Performance
from sitl_mock.mission_runner import MissionRunner, RunnerEvents
from sitl_mock.raw_gcs import RawGcs, waypoints
from uavmon.mission.items import MissionItem


def pymavlink_upload_rate(v: MockVehicle, count: int, repeats: int) -> float:
    gcs = RawGcs(v.port())
    items = waypoints(v.home, count, with_home=v.flavour.home_at_seq0, step_deg=1e-6)
    rates = []
    for _ in range(repeats):
        gcs.drain()
        t0 = time.perf_counter()
        result = gcs.upload(items, timeout=60)
        elapsed = time.perf_counter() - t0
        if result != 0 or len(v.mission_items()) != count:
            raise RuntimeError(f"pymavlink upload of {count} failed: {result}")
        rates.append(count / elapsed)
    gcs.close()
    return statistics.median(rates)


def mavsdk_upload_rate(v: MockVehicle, count: int, repeats: int) -> float:
    from mavsdk import ComponentType, Configuration, Mavsdk
    from mavsdk.plugins.mission_raw import MissionItem as SdkItem
    from mavsdk.plugins.mission_raw import MissionRaw

    port = free_udp_port()
    v.add_link(f"udpout:127.0.0.1:{port}")
    sdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    try:
        sdk.add_any_connection(f"udpin://127.0.0.1:{port}")
        system = sdk.first_autopilot(10.0)
        if system is None:
            raise RuntimeError("MAVSDK found no autopilot")
        raw = MissionRaw(system)
        ours = waypoints(v.home, count, with_home=v.flavour.home_at_seq0, step_deg=1e-6)
        items = [SdkItem(i.seq, i.frame, i.command, int(n == 0), 1, i.param1, i.param2, i.param3, i.param4,
                         i.x, i.y, i.z, 0) for n, i in enumerate(ours)]
        rates = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            raw.upload_mission(items)
            rates.append(count / (time.perf_counter() - t0))
            if len(v.mission_items()) != count:
                raise RuntimeError(f"MAVSDK upload of {count} left {len(v.mission_items())} items")
        return statistics.median(rates)
    finally:
        sdk.destroy()


def bench_uploads(repeats: int) -> None:
    print(f"Mission upload throughput (items/s, median of {repeats})")
    print(f"{'autopilot':<10} {'items':>6} {'pymavlink':>10} {'MAVSDK':>10}")
    for name, flavour in FLAVOURS.items():
        limit = flavour.item_limits[0]
        with MockVehicle(autopilot=name, speedup=1) as v:
            for count in (100, 500, limit):
                raw = pymavlink_upload_rate(v, count, repeats)
                sdk = mavsdk_upload_rate(v, count, repeats)
                print(f"{name:<10} {count:>6} {raw:>10.0f} {sdk:>10.0f}")


NOMINAL_HZ = {"GLOBAL_POSITION_INT": 5.0, "ATTITUDE": 15.0}


def count_client(port: int, window_s: float) -> None:
    """Run as a separate process (so the client's parsing does not share the vehicle's
    interpreter): print each stream's messages per simulated second, by their time_boot_ms."""
    gcs = RawGcs(port)
    gcs.wait("HEARTBEAT")
    stamps: dict[str, list[int]] = {name: [] for name in NOMINAL_HZ}
    deadline = time.monotonic() + window_s
    while time.monotonic() < deadline:
        msg = gcs.conn.recv_match(blocking=True, timeout=0.1)
        if msg is not None and msg.get_type() in stamps:
            stamps[msg.get_type()].append(msg.time_boot_ms)
    rates = {name: ((len(s) - 1) / ((s[-1] - s[0]) / 1000.0) if len(s) > 2 and s[-1] > s[0] else 0.0)
             for name, s in stamps.items()}
    print(json.dumps(rates))


def bench_telemetry(speedups: list[float], window_s: float, cap: float) -> None:
    """Rates per simulated second; the loop's CPU share (whole process) alongside."""
    nominal = NOMINAL_HZ
    print(f"\nTelemetry per simulated second, PX4 default streams, wall cap {cap:g} Hz per stream")
    header = " ".join(f"{k + f' ({v:g} Hz)':>26}" for k, v in nominal.items())
    print(f"{'speedup':>8} {header}{'vehicle CPU':>12}")
    best = dict.fromkeys(nominal, 0.0)
    failed: set[str] = set()
    for speedup in speedups:
        with MockVehicle(autopilot="px4", speedup=speedup, timing=Timing(max_stream_hz=cap)) as v:
            cpu0, wall0 = time.process_time(), time.perf_counter()
            out = subprocess.run([sys.executable, __file__, "--count-client", str(v.port()), str(window_s)],
                                 capture_output=True, text=True, check=True, timeout=window_s + 30).stdout
            cpu = (time.process_time() - cpu0) / (time.perf_counter() - wall0)
            rates = json.loads(out.strip().splitlines()[-1])
        at_nominal = {k: rates[k] >= 0.95 * nominal[k] for k in nominal}
        ok = all(at_nominal.values())
        for k, good in at_nominal.items():
            if not good:
                failed.add(k)
            elif k not in failed:
                best[k] = speedup
        cells = " ".join(f"{rates[k]:>26.2f}" for k in nominal)
        print(f"{speedup:>8g} {cells}{cpu:>12.0%}" + ("" if ok else "   degraded"))
    print("highest speedup with every lower one at the nominal simulated rate: "
          + ", ".join(f"{k} {v:g}x" for k, v in best.items()))


def bench_kinematics(hours: float) -> None:
    flavour = FLAVOURS["px4"]
    flight = Flight(Performance(5.0, 1.5, 0.7))
    legs = []
    items = [MissionItem(0, 6, 22, z=20.0)]
    # a square of 1 km legs, repeated with DO_JUMP until the hours are flown
    corners = [(1000.0, 0.0), (1000.0, 1000.0), (0.0, 1000.0), (0.0, 0.0)]
    for i, (e, n) in enumerate(corners, start=1):
        items.append(MissionItem(i, 6, 16, param1=5.0, x=int(e), y=int(n), z=20.0))
    items.append(MissionItem(5, 2, 177, param1=1.0, param2=-1.0))

    def to_enu(item: MissionItem) -> tuple[float, float, float]:
        return (float(item.x), float(item.y), item.z)

    runner = MissionRunner(flight, flavour, to_enu, RunnerEvents(
        reached=lambda seq, t: legs.append(seq), current_changed=lambda seq: None, completed=lambda t: None,
        touched_down=lambda t: None, rtl_params=lambda: (60.0, 0.0)))
    runner.set_items(items)
    runner.start(0.0, 0)
    sim_s = hours * 3600
    t0 = time.process_time()
    flight.advance(sim_s)
    cpu = time.process_time() - t0
    print(f"\nKinematics: {hours:g} simulated hours, {len(legs)} items reached, {cpu * 1000:.1f} ms CPU "
          f"({sim_s / max(cpu, 1e-9):.3g} simulated s per CPU s, independent of --speedup)")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--count-client", nargs=2, metavar=("PORT", "SECONDS"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.count_client:
        count_client(int(args.count_client[0]), float(args.count_client[1]))
        return 0
    repeats = 1 if args.quick else 3
    speedups = [1, 10, 20, 50, 100] if args.quick else [1, 2, 5, 10, 20, 50, 100, 200, 500, 1000]
    window = 1.0 if args.quick else 2.0
    bench_uploads(repeats)
    bench_telemetry(speedups, window, Timing().max_stream_hz)  # the default cap
    bench_telemetry(speedups, window, 1e9)  # uncapped: where the machine itself runs out
    bench_kinematics(70.0)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
