"""Mission transfers (and the closed loop) through the lossy proxy: success, time, resends.

    python tools/bench_loss.py                      # 5 % and 20 % loss, 20 and 200 items, 5 attempts
    python tools/bench_loss.py --attempts 3 --markdown
    python tools/bench_loss.py --no-transfers --loop 5 --markdown   # the closed loop at 10 % loss
    python tools/bench_loss.py --faults loss=0.2,duplicate=0.05,reorder=0.05,delay=10ms,jitter=5ms
    python tools/bench_loss.py --no-transfers --compare 3 --markdown  # lossy against clean, x200

For each autopilot flavour a mock vehicle runs in its own process (`python -m sitl_mock`,
speedup 10, its default timers) with two links: one behind an in-process `LossyProxy` that
drops (and optionally duplicates, delays, reorders) datagrams in both directions, ACKs
included, for `uavmon.mavlink` with its default transfer settings (0.5 s per step, resend
budget from the measured loss); one direct, for a loss-free read-back by a bare pymavlink
ground station after every transfer. An upload counts as a success when it returned and the
vehicle holds exactly that mission; a failed upload must leave what the error says (the
previous mission, or a mission it calls incomplete); anything else is *wrong* (must be 0).
A download is a success when it returned exactly what the direct read-back sees.

`--loop` adds the closed loop: `uavmon-fly --mock --mock-faults loss=R` (both of the mock's
links, ACKs, heartbeats and position reports through the proxy) on a short scenario, a few
seeds per flavour; a flight counts when it completed, and its events are lost if the heads
handed over an id the flight did not count (or counted twice: both must be 0).

`--compare` flies the same 4-h flight (`COMPARE_SCENARIO`: the default zebras, 4 x 4 over
10 km, the mock at x200, where a wall second is 200 s of flight) once on a clean link and once
through a relay that loses 10 % and duplicates 2 % of the datagrams each way, per seed, and
sets the lossy flights' events, VoI and legs against the clean ones', with the idle time (and
its waits) and resends that explain a gap.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO_ROOT))

from sitl_mock import DEFAULT_HOME  # noqa: E402
from sitl_mock.link_faults import Faults, parse_faults  # noqa: E402
from sitl_mock.lossy_proxy import LossyProxy  # noqa: E402
from sitl_mock.raw_gcs import RawGcs, waypoints  # noqa: E402
from uavmon.mavlink import MissionTransferFailed, Vehicle  # noqa: E402
from uavmon.mavlink.mission_transfers import list_difference  # noqa: E402
from uavmon.mission.items import MissionItem  # noqa: E402


@dataclass
class Cell:
    """One row of the table: a flavour, a fault setting, a size, an operation."""

    flavour: str
    faults: str
    items: int
    operation: str
    attempts: int = 0
    successes: int = 0
    wrong: int = 0
    seconds: list[float] = field(default_factory=list)
    resends: list[int] = field(default_factory=list)
    errors: list[str] = field(default_factory=list)

    def row(self) -> dict[str, object]:
        return {"flavour": self.flavour, "faults": self.faults, "items": self.items,
                "operation": self.operation, "successes": self.successes, "attempts": self.attempts,
                "median_s": round(statistics.median(self.seconds), 2) if self.seconds else None,
                "median_resends": statistics.median(self.resends) if self.resends else None,
                "wrong": self.wrong, "errors": self.errors}


class MockProcess:
    """`python -m sitl_mock` with two udpin links; reads back where they listen."""

    def __init__(self, flavour: str, speedup: float) -> None:
        env = {**os.environ, "PYTHONPATH": str(REPO_ROOT)}
        self.proc = subprocess.Popen([sys.executable, "-m", "sitl_mock", "--autopilot", flavour,
                                      "--speedup", str(speedup), "--link", "udpin:127.0.0.1:0",
                                      "--link", "udpin:127.0.0.1:0"], cwd=REPO_ROOT, env=env,
                                     stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
        banner = self.proc.stdout.readline()
        self.ports = [int(part.split(":")[2].rstrip(",")) for part in banner.split()
                      if part.startswith("udpin:")]

    def close(self) -> None:
        self.proc.terminate()
        self.proc.wait(timeout=10)


def on_board(port: int, home_offset: int) -> list[MissionItem]:
    gcs = RawGcs(port, sysid=250)
    try:
        for _ in range(5):
            got = gcs.download(timeout=3.0)
            if got is not None:
                return [MissionItem(seq=m.seq, frame=m.frame, command=m.command, param1=m.param1,
                                    param2=m.param2, param3=m.param3, param4=m.param4, x=m.x, y=m.y,
                                    z=m.z) for m in got][home_offset:]
        raise RuntimeError("the direct link could not read the mission")
    finally:
        gcs.close()


def measure_flavour(flavour: str, fault_settings: list[Faults], sizes: list[int], attempts: int,
                    speedup: float, seed: int) -> list[Cell]:
    mock = MockProcess(flavour, speedup)
    cells: list[Cell] = []
    home_offset = 1 if flavour == "ardupilot" else 0
    try:
        with LossyProxy(("127.0.0.1", mock.ports[0]), seed=seed) as proxy, \
                Vehicle.connect(f"udpout:127.0.0.1:{proxy.port}", timeout_s=20) as vehicle:
            for faults in fault_settings:
                proxy.set_faults(forward=faults, reverse=faults)
                time.sleep(2.0)  # let the loss meter see the new link
                for size in sizes:
                    up = Cell(flavour, faults.describe(), size, "upload")
                    down = Cell(flavour, faults.describe(), size, "download")
                    cells += [up, down]
                    for attempt in range(attempts):
                        items = waypoints(DEFAULT_HOME, size, alt=20.0 + attempt % 2)  # each a change
                        previous = on_board(mock.ports[1], home_offset)
                        upload_once(vehicle, up, items, previous, mock.ports[1], home_offset)
                        download_once(vehicle, down, mock.ports[1], home_offset)
                    print(f"{flavour} {faults.describe()} {size}: upload {up.successes}/{up.attempts}, "
                          f"download {down.successes}/{down.attempts}", file=sys.stderr, flush=True)
    finally:
        mock.close()
    return cells


def upload_once(vehicle: Vehicle, cell: Cell, items: list[MissionItem], previous: list[MissionItem],
                port: int, home_offset: int) -> None:
    flavour = vehicle.flavour
    resends = vehicle.protocol.resends
    cell.attempts += 1
    start = time.monotonic()
    try:
        vehicle.upload_mission(items)
    except MissionTransferFailed as failure:
        cell.errors.append(str(failure))
        got = on_board(port, home_offset)
        kept = list_difference(previous, got, flavour) is None
        if not (kept or "INCOMPLETE" in failure.vehicle_state):
            cell.wrong += 1
        return
    cell.seconds.append(time.monotonic() - start)
    cell.resends.append(vehicle.protocol.resends - resends)
    if list_difference(items, on_board(port, home_offset), flavour) is None:
        cell.successes += 1
    else:
        cell.wrong += 1


def download_once(vehicle: Vehicle, cell: Cell, port: int, home_offset: int) -> None:
    resends = vehicle.protocol.resends
    cell.attempts += 1
    start = time.monotonic()
    try:
        got = vehicle.download_mission().items
    except MissionTransferFailed as failure:
        cell.errors.append(str(failure))
        return
    cell.seconds.append(time.monotonic() - start)
    cell.resends.append(vehicle.protocol.resends - resends)
    if list_difference(on_board(port, home_offset), got, vehicle.flavour) is None:
        cell.successes += 1
    else:
        cell.wrong += 1


LOOP_SCENARIO = ["--dataset", "zebra:animals=100", "--hours", "1", "--area-km", "10", "--speedup", "500",
                 "--margin", "40", "--item-timeout", "0.05", "--planner", "mdp", "--quiet"]


def measure_loop(flavour: str, loss: float, seeds: int) -> dict[str, object]:
    """`uavmon-fly --mock` through the lossy proxy, `seeds` flights; their event accounting."""
    import tempfile

    row: dict[str, object] = {"flavour": flavour, "loss": loss, "flights": seeds, "completed": 0,
                              "handed_over": 0, "counted": 0, "lost": 0, "counted_twice": 0, "retries": 0,
                              "late": 0, "idle_s": 0.0, "wall_s": []}
    env = {**os.environ, "PYTHONPATH": str(REPO_ROOT)}
    for seed in range(seeds):
        with tempfile.TemporaryDirectory() as folder:
            out = Path(folder) / "fly.json"
            done = subprocess.run([sys.executable, "-m", "uavmon.cli.fly", "--mock", "--autopilot", flavour,
                                   *LOOP_SCENARIO, "--mock-faults", f"loss={loss}", "--seed", str(seed),
                                   "--json", str(out)], cwd=REPO_ROOT, env=env, capture_output=True,
                                  text=True, timeout=600)
            if done.returncode != 0 or not out.exists():
                print(f"loop {flavour} {loss} seed {seed}: {done.stderr.strip()[-300:]}", file=sys.stderr)
                continue
            [result] = json.loads(out.read_text())
        flight = result["flight"]
        [events] = flight["events"]
        row["completed"] += int(flight["runs_completed"] == 1 and not result["partial"])
        for key in ("handed_over", "counted", "lost", "counted_twice"):
            row[key] += events[key]
        row["counted_twice"] += events["counted_not_handed_over"]  # an extra count either way
        row["retries"] += flight["retries"]
        row["late"] += flight["late_arrivals"]
        row["idle_s"] += flight["idle_s"]["total"]
        row["wall_s"].append(flight["wall_s"]["total"])
    print(f"loop {flavour} loss {loss}: {row['completed']}/{seeds}, lost {row['lost']}", file=sys.stderr)
    return row


COMPARE_SCENARIO = ["--hours", "4", "--area-km", "10", "--speedup", "200", "--planner", "mdp", "--quiet"]
COMPARE_FAULTS = "loss=0.1,duplicate=0.02"


def fly_once(flavour: str, seed: int, faults: str | None) -> dict[str, object] | None:
    """One `uavmon-fly --mock` of COMPARE_SCENARIO; its figures, or None if it failed."""
    import tempfile

    env = {**os.environ, "PYTHONPATH": str(REPO_ROOT)}
    extra = [] if faults is None else ["--mock-faults", faults]
    with tempfile.TemporaryDirectory() as folder:
        out = Path(folder) / "fly.json"
        done = subprocess.run([sys.executable, "-m", "uavmon.cli.fly", "--mock", "--autopilot", flavour,
                               *COMPARE_SCENARIO, *extra, "--seed", str(seed), "--json", str(out)],
                              cwd=REPO_ROOT, env=env, capture_output=True, text=True, timeout=1200)
        if done.returncode != 0 or not out.exists():
            print(f"compare {flavour} {faults} seed {seed}: {done.stderr.strip()[-300:]}", file=sys.stderr)
            return None
        [result] = json.loads(out.read_text())
    flight = result["flight"]
    return {"events": result["events_collected"]["mean"], "voi": result["voi_total"]["mean"],
            "generated": result["events_generated"], "legs": flight["decisions"]["mean"],
            "idle_s": flight["idle_s"]["total"], "idle_waits": flight["idle_s"]["waits"],
            "max_wait_s": flight["idle_s"]["max_wait"], "retries": flight["retries"],
            "late": flight["late_arrivals"], "short": flight["short_visits"],
            "lost": flight["events"][0]["lost"], "wall_s": flight["wall_s"]["total"]}


def measure_compare(flavour: str, seeds: int) -> dict[str, object]:
    """The lossy flights against the clean ones, summed over `seeds` seeds."""
    keys = ("events", "voi", "generated", "legs", "idle_s", "idle_waits", "retries", "late", "short",
            "lost", "wall_s")
    row: dict[str, object] = {"flavour": flavour, "faults": COMPARE_FAULTS, "seeds": seeds, "flown": 0,
                              "clean": dict.fromkeys(keys, 0.0), "lossy": dict.fromkeys(keys, 0.0),
                              "per_seed": []}
    for seed in range(seeds):
        clean, lossy = fly_once(flavour, seed, None), fly_once(flavour, seed, COMPARE_FAULTS)
        row["per_seed"].append({"seed": seed, "clean": clean, "lossy": lossy})
        if clean is None or lossy is None:
            continue
        row["flown"] += 1
        for key in keys:
            row["clean"][key] += clean[key]
            row["lossy"][key] += lossy[key]
        print(f"compare {flavour} seed {seed}: events {lossy['events']:g}/{clean['events']:g}, "
              f"VoI {lossy['voi']:.1f}/{clean['voi']:.1f}, legs {lossy['legs']:g}/{clean['legs']:g}, "
              f"idle {lossy['idle_s']:.0f} s in {lossy['idle_waits']} waits", file=sys.stderr, flush=True)
    clean, lossy = row["clean"], row["lossy"]
    for key in ("events", "voi", "legs"):
        row[f"{key}_ratio"] = lossy[key] / clean[key] if clean[key] else None
    return row


def compare_markdown(rows: list[dict[str, object]]) -> str:
    lines = ["| autopilot | link | seeds | events (clean) | VoI (clean) | legs (clean) | idle s (waits) | "
             "resends | late visits |", "|---|---|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        c, lo = r["clean"], r["lossy"]

        def pct(key: str, r: dict[str, object] = r) -> str:
            ratio = r[f"{key}_ratio"]
            return "–" if ratio is None else f"{100 * ratio:.0f} %"

        lines.append(f"| {r['flavour']} | {r['faults']} | {r['flown']} / {r['seeds']} | "
                     f"{lo['events']:g} ({c['events']:g}, {pct('events')}) | "
                     f"{lo['voi']:.1f} ({c['voi']:.1f}, {pct('voi')}) | "
                     f"{lo['legs']:g} ({c['legs']:g}, {pct('legs')}) | "
                     f"{lo['idle_s']:.0f} ({lo['idle_waits']:g}) | {lo['retries']:g} | {lo['late']:g} |")
    return "\n".join(lines)


def per_seed_markdown(rows: list[dict[str, object]]) -> str:
    """Each seed's lossy flight against its clean twin (the target is per flight, not summed)."""
    lines = ["| autopilot | seed | events lossy / clean | VoI lossy / clean | late visits lossy (clean) | "
             "idle s lossy (clean) | resends |", "|---|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        for s in r["per_seed"]:
            clean, lossy = s["clean"], s["lossy"]
            if clean is None or lossy is None:
                lines.append(f"| {r['flavour']} | {s['seed']} | – | – | – | – | – |")
                continue

            def ratio(key: str, clean: dict = clean, lossy: dict = lossy) -> str:
                return f"{100 * lossy[key] / clean[key]:.0f} %" if clean[key] else "–"

            lines.append(f"| {r['flavour']} | {s['seed']} | {lossy['events']:g} / {clean['events']:g} "
                         f"({ratio('events')}) | {lossy['voi']:.1f} / {clean['voi']:.1f} ({ratio('voi')}) | "
                         f"{lossy['late']:g} ({clean['late']:g}) | "
                         f"{lossy['idle_s']:.0f} ({clean['idle_s']:.0f}) | {lossy['retries']:g} |")
    return "\n".join(lines)


def loop_markdown(rows: list[dict[str, object]]) -> str:
    lines = ["| autopilot | loss (each way, both links) | flights completed | events handed over | "
             "counted | lost | counted twice (or never handed over) | resends | late visits | "
             "median wall time |",
             "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        wall = f"{statistics.median(r['wall_s']):.1f} s" if r["wall_s"] else "–"
        lines.append(f"| {r['flavour']} | {100 * r['loss']:g} % | {r['completed']} / {r['flights']} | "
                     f"{r['handed_over']} | {r['counted']} | {r['lost']} | {r['counted_twice']} | "
                     f"{r['retries']} | {r['late']} | {wall} |")
    return "\n".join(lines)


def markdown(rows: list[dict[str, object]]) -> str:
    lines = ["| autopilot | link (each way) | items | transfer | successes / attempts | median time | "
             "median resends | wrong missions |", "|---|---|---:|---|---:|---:|---:|---:|"]
    for r in rows:
        median = "–" if r["median_s"] is None else f"{r['median_s']:.1f} s"
        resends = "–" if r["median_resends"] is None else f"{r['median_resends']:g}"
        lines.append(f"| {r['flavour']} | {r['faults']} | {r['items']} | {r['operation']} | "
                     f"{r['successes']} / {r['attempts']} | {median} | {resends} | {r['wrong']} |")
    return "\n".join(lines)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--attempts", type=int, default=5)
    parser.add_argument("--sizes", default="20,200")
    parser.add_argument("--faults", action="append", default=None,
                        help="a fault spec per setting (default: loss=0.05 and loss=0.2)")
    parser.add_argument("--flavours", default="ardupilot,px4")
    parser.add_argument("--speedup", type=float, default=10.0)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--loop", type=int, default=0, metavar="SEEDS",
                        help="also fly the closed loop through 10 %% loss, SEEDS flights per flavour")
    parser.add_argument("--compare", type=int, default=0, metavar="SEEDS",
                        help="also fly COMPARE_SCENARIO clean and through 10 %% loss, 2 %% duplicates "
                             "(x200), SEEDS seeds per flavour")
    parser.add_argument("--no-transfers", action="store_true", help="only the closed loop")
    parser.add_argument("--markdown", action="store_true", help="print the tables of docs/reliability.md")
    parser.add_argument("--json", metavar="OUT", help="write every row (with its errors) as JSON")
    args = parser.parse_args()
    settings = [parse_faults(spec) for spec in (args.faults or ["loss=0.05", "loss=0.2"])]
    sizes = [int(s) for s in args.sizes.split(",")]
    started = time.monotonic()
    cells = []
    flavours = args.flavours.split(",")
    if not args.no_transfers:
        for flavour in flavours:
            cells += measure_flavour(flavour, settings, sizes, args.attempts, args.speedup, args.seed)
    rows = [cell.row() for cell in cells]
    loops = [measure_loop(flavour, 0.1, args.loop) for flavour in flavours] if args.loop else []
    compares = [measure_compare(flavour, args.compare) for flavour in flavours] if args.compare else []
    if args.json:
        from uavmon.atomic import write_text

        write_text(args.json, json.dumps({"transfers": rows, "loop": loops, "compare": compares},
                                         indent=1) + "\n")
    if args.markdown:
        tables = [markdown(rows) if rows else "", loop_markdown(loops) if loops else "",
                  compare_markdown(compares) if compares else "",
                  per_seed_markdown(compares) if compares else ""]
        print("\n\n".join(t for t in tables if t))
    else:
        print(json.dumps({"transfers": [{k: v for k, v in r.items() if k != "errors"} for r in rows],
                          "loop": loops, "compare": [{k: v for k, v in r.items() if k != "per_seed"}
                                                     for r in compares]}, indent=1))
    print(f"({time.monotonic() - started:.0f} s)", file=sys.stderr)
    ok = all(r["wrong"] == 0 for r in rows) and all(r["lost"] == 0 and r["counted_twice"] == 0 for r in loops)
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
