"""Wall time of flights on ArduPilot SITL at several speedups, and where SITL starts to starve.

    flock /work/sitl.lock python tools/bench_sitl.py --probe --speedups 10,20,50
    flock /work/sitl.lock python tools/bench_sitl.py --speedups 10,20 --hours 1,10

`--probe` boots a fresh SITL per speedup and flies the recorder's copter flow (arm, take
off, a short mission, RTL, touchdown): it holds if it arms, lands, disarms and never says
"Internal errors ... flow_of_ctrl". Otherwise each (speedup, hours) pair boots a fresh SITL
and runs `--command` against it ({connection}, {hours}, {speedup} are filled in), by default
a `uavmon-fly --connect` flight; the table gives wall s and wall s per flight hour. A run
that overruns `--slack` times its expected wall time is killed and reported as such.
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from sitl_mock.ardupilot_sitl import Sitl, SitlFailed, SitlUnavailable, binary_for  # noqa: E402
from sitl_mock.conformance import Session  # noqa: E402
from tools.record_sitl import SESSIONS  # noqa: E402

DEFAULT_COMMAND = ("uavmon-fly --connect {connection} --origin 0.29,36.90 --area-km 4 --grid 4 "
                   "--hours {hours} --planner mdp --speed 10 --quiet")


def parse_list(text: str) -> list[float]:
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected numbers separated by commas, got {text!r}") from None
    if not values or any(v <= 0 for v in values):
        raise argparse.ArgumentTypeError(f"expected positive numbers, got {text!r}")
    return values


def probe(binary: Path, speedup: float) -> dict[str, Any]:
    """The copter flow at `speedup`: did it arm, fly to the end and stay fed?"""
    row: dict[str, Any] = {"speedup": speedup}
    start = time.monotonic()
    try:
        with Sitl("copter", binary, speedup=speedup) as sitl:
            session = Session.open(sitl.connection, speedup, heartbeat_timeout_s=60.0)
            try:
                answers = {}
                for step in SESSIONS["flow"]("copter"):
                    answers[step["id"]] = session.run(step)
                    if sitl.starved():
                        break
            finally:
                session.close()
            achieved = session.achieved_speedup()
            row["achieved_speedup"] = None if achieved is None else round(achieved, 1)
            row["armed"] = bool(answers.get("takeoff/arm", {}).get("armed"))
            end = answers.get("mission/to the end", {})
            row["landed_disarmed"] = bool(end.get("reached"))
            row["items_reached"] = end.get("item_reached")
            row["starved"] = sitl.starved()
    except (SitlFailed, ConnectionError) as exc:
        row["error"] = str(exc)
    row["wall_s"] = round(time.monotonic() - start, 1)
    row["holds"] = bool(row.get("armed") and row.get("landed_disarmed") and not row.get("starved")
                        and "error" not in row)
    return row


def run_command(binary: Path, template: str, speedup: float, hours: float, slack: float,
                grace_s: float = 120.0) -> dict[str, Any]:
    """One flight command against a fresh SITL; killed (and said so) past its time budget."""
    row: dict[str, Any] = {"speedup": speedup, "hours": hours}
    budget = hours * 3600.0 / speedup * slack + grace_s
    try:
        with Sitl("copter", binary, speedup=speedup) as sitl:
            argv = shlex.split(template.format(connection=sitl.connection, hours=f"{hours:g}",
                                               speedup=f"{speedup:g}"))
            start = time.monotonic()
            proc = subprocess.Popen(argv, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                    start_new_session=True)
            try:
                _out, err = proc.communicate(timeout=budget)
                row["status"] = proc.returncode
                row["last_line"] = (err.strip().splitlines() or [""])[-1][:200]
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGTERM)
                try:
                    proc.communicate(timeout=10)
                except subprocess.TimeoutExpired:
                    os.killpg(proc.pid, signal.SIGKILL)
                    proc.communicate()
                row["status"] = "timeout"
                row["last_line"] = f"killed after {budget:.0f} s (expected {hours * 3600 / speedup:.0f} s)"
            row["wall_s"] = round(time.monotonic() - start, 1)
            # Only a flight that ran to its end has a wall time per flight hour.
            row["wall_s_per_flight_h"] = round(row["wall_s"] / hours, 1) if row["status"] == 0 else None
            row["starved"] = sitl.starved()
    except (SitlFailed, FileNotFoundError) as exc:
        row["status"] = "error"
        row["last_line"] = str(exc)
    return row


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--speedups", type=parse_list, default=[10.0, 20.0, 50.0])
    p.add_argument("--hours", type=parse_list, default=[1.0, 10.0])
    p.add_argument("--probe", action="store_true", help="fly the short copter flow instead of --command")
    p.add_argument("--command", default=DEFAULT_COMMAND, help="default: %(default)s")
    p.add_argument("--slack", type=float, default=3.0, help="kill a run after slack x its expected wall time")
    p.add_argument("--grace", type=float, default=120.0,
                   help="wall seconds added to each run's budget for boot, waits and upload "
                        "(default %(default)g)")
    p.add_argument("--json", type=Path, help="write the rows as JSON")
    args = p.parse_args(argv)
    try:
        binary = binary_for("copter")
    except SitlUnavailable as exc:
        print(f"bench_sitl: error: {exc}", file=sys.stderr)
        return 2
    rows = []
    for speedup in args.speedups:
        if args.probe:
            row = probe(binary, speedup)
            print(f"x{speedup:g}: {'holds' if row['holds'] else 'FAILS'}  armed {row.get('armed')}  "
                  f"landed+disarmed {row.get('landed_disarmed')}  starved {row.get('starved')!r}  "
                  f"achieved x{row.get('achieved_speedup')}  "
                  f"{row['wall_s']} s wall  {row.get('error', '')}", flush=True)
            rows.append(row)
            continue
        for hours in args.hours:
            row = run_command(binary, args.command, speedup, hours, args.slack, args.grace)
            per_h, verdict = row.get("wall_s_per_flight_h"), "ok" if row["status"] == 0 else "FAILED"
            print(f"x{speedup:g} {hours:g} h: {verdict} (status {row['status']})"
                  f"  wall {row.get('wall_s')} s  ({'-' if per_h is None else per_h} s per flight h)  "
                  f"starved {row.get('starved')!r}  {row['last_line']}", flush=True)
            rows.append(row)
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1) + "\n")
    ok = all(r.get("holds", r.get("status") == 0) for r in rows)
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
