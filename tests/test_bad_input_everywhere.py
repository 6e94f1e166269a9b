"""Every place a user types or loads something, fed something wrong: one line on stderr that
says what and where, exit status 2, no traceback, nothing written.

The table runs each command line through the command's real `main` in this process (the
parsers, checks and error handling are exactly those of the console scripts, without a
Python start-up per row); `test_the_real_entry_points_behave_the_same` runs a few rows as
the subprocesses a user starts.
"""

from __future__ import annotations

import contextlib
import io
import os
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest

import sitl_mock.cli
import sitl_mock.lossy_proxy
import uavmon.cli.fly
import uavmon.cli.main

pytestmark = pytest.mark.timeout(60)
REPO_ROOT = Path(__file__).resolve().parents[1]
WAYPOINTS = str(REPO_ROOT / "missions" / "tsp_4x4_nanyuki.waypoints")
KEY = "5a" * 32
NOWHERE = "udpin:127.0.0.1:9"  # never reached: every row fails before the network
UP = f"mission upload {WAYPOINTS} --connect {NOWHERE}"
DOWN = f"mission download --connect {NOWHERE}"
TO = "--to 127.0.0.1:5"

MAINS: dict[str, Callable[[list[str]], int]] = {
    "uavmon": uavmon.cli.main.main,
    "uavmon-fly": uavmon.cli.fly.main,
    "sitl_mock": sitl_mock.cli.main,
    "sitl_mock.lossy_proxy": sitl_mock.lossy_proxy.main,
}


def write_inputs(folder: Path) -> None:
    """The malformed files the table loads."""
    (folder / "bad.csv").write_text("timestamp,location-long,location-lat,individual-local-identifier\n"
                                    "2005-07-14 05:35:00,31.5,-24.5,A\n"
                                    "2005-07-14 06:35:00,east,-24.5,A\n")
    (folder / "nocols.csv").write_text("when,x,y\n1,2,3\n")
    (folder / "badtime.csv").write_text("timestamp,location-long,location-lat,individual-local-identifier\n"
                                        "yesterday,31.5,-24.5,A\n")
    (folder / "bad.waypoints").write_text("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t0.63\t36.56\t1800\t1\n"
                                          "1\t0\t3\t16\t0\t0\t0\t0\tnorth\t36.56\t30\t1\n")
    (folder / "short.waypoints").write_text("QGC WPL 110\n0\t1\t0\t16\t0\t0\n")
    (folder / "bad.plan").write_text('{"fileType": "Plan", "mission": {"items": [}')
    (folder / "notaplan.plan").write_text('{"fileType": "Something"}')
    (folder / "bad.kml").write_text("<kml><Document><Placemark></Document></kml>")
    (folder / "bad.geojson").write_text('{"type": "FeatureCollection", "features": 3}')
    (folder / "high.waypoints").write_text("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t0.63\t36.56\t1800\t1\n"
                                           "1\t0\t3\t16\t0\t0\t0\t0\t0.63\t36.56\t500\t1\n")
    (folder / "junk.key").write_text("not a key\n")
    (folder / "store.json").write_text('{"format": "sitl_mock-mission-store", "autopilot": "px4", '
                                       '"lists": {"mission": [{"seq": "one"}]}}')
    (folder / "a_file").write_text("a file, not a folder\n")
    (folder / "fake.csv.gz").write_bytes(b"\x1f\x8b\x08garbage")
    (folder / "empty.csv").write_text("")
    (folder / "binary.waypoints").write_bytes(bytes(range(128, 256)) * 4)


ROWS: list[tuple[str, str, str]] = [
    # uavmon simulate
    ("uavmon", "simulate --planner mdp,astar", "--planner: unknown planner 'astar'"),
    ("uavmon", "simulate --runs 0", "--runs: must be within 1..100000, got '0'"),
    ("uavmon", "simulate --runs many", "--runs: expected a whole number, got 'many'"),
    ("uavmon", "simulate --grid 3x", "--grid: expected N or ROWSxCOLS, got '3x'"),
    ("uavmon", "simulate --epsilon 1.5", "--epsilon: must be within [0, 1], got '1.5'"),
    ("uavmon", "simulate --gamma nan", "--gamma: expected a finite number, got 'nan'"),
    ("uavmon", "simulate --hours -2", "--hours: must be positive, got '-2'"),
    ("uavmon", "simulate --area-km 10xwide", "--area-km: expected a number, got 'wide'"),
    ("uavmon", "simulate --seed -1", "--seed: must not be negative, got '-1'"),
    ("uavmon", "simulate --dt-stay 0", "--dt-stay: must be positive, got '0'"),
    ("uavmon", "simulate --dataset zebra:legs=4", "unknown option 'legs=4'"),
    ("uavmon", "simulate --dataset missing.csv", "missing.csv: no such file"),
    ("uavmon", "simulate --dataset bad.csv", "bad.csv:3: column 'location-long'"),
    ("uavmon", "simulate --dataset nocols.csv", "nocols.csv"),
    ("uavmon", "simulate --dataset badtime.csv", "badtime.csv:2: column 'timestamp'"),
    ("uavmon", "simulate --json a_file/out.json", "--json: cannot write 'a_file/out.json'"),
    ("uavmon", "simulate --json .", "--json: '.' is a folder, not a file"),
    ("uavmon", "simulate --plots a_file", "--plots: 'a_file' exists and is not a folder"),
    ("uavmon", "simulate --bogus", "unrecognized arguments: --bogus"),
    ("uavmon", "simulate --runs", "argument --runs: expected one argument"),
    ("uavmon", "fly-to-the-moon", "invalid choice: 'fly-to-the-moon'"),
    # uavmon tracks
    ("uavmon", "tracks", "the following arguments are required: DATASET"),
    ("uavmon", "tracks zebras", "unknown dataset 'zebras'"),
    ("uavmon", "tracks zebra --seed x", "argument --seed: invalid int value: 'x'"),
    ("uavmon", "tracks bad.csv", "bad.csv:3: column 'location-long'"),
    ("uavmon", "tracks fake.csv.gz", "fake.csv.gz: damaged gzip data"),
    ("uavmon", "tracks empty.csv", "empty.csv: the file is empty"),
    ("uavmon", "tracks zebra --export a_file/z.csv", "--export: cannot write 'a_file/z.csv'"),
    # uavmon export
    ("uavmon", "export --planner tsp", "the following arguments are required: -o/--output"),
    ("uavmon", "export --planner dijkstra -o x.plan", "--planner: unknown planner 'dijkstra'"),
    ("uavmon", "export --planner tsp -o x.txt", "unknown mission file extension '.txt'"),
    ("uavmon", "export --planner tsp -o x.plan --origin 95,0", "--origin: latitude 95 is outside [-90, 90]"),
    ("uavmon", "export --planner tsp -o x.plan --origin here", "--origin: expected LAT,LON"),
    ("uavmon", "export --planner tsp -o x.plan --alt 500", "above home is outside [0, 120] m"),
    ("uavmon", "export --planner tsp -o x.plan --alt-limit 0", "--alt-limit: must be a positive number"),
    ("uavmon", "export --planner tsp -o x.plan --frame amsl", "argument --frame: invalid choice: 'amsl'"),
    ("uavmon", "export --planner tsp -o x.plan --speed fast", "--speed: expected a number, got 'fast'"),
    ("uavmon", "export --planner tsp -o x.plan --home 10,10", "is outside the network area"),
    ("uavmon", "export --planner tsp -o x.plan --cycles 0", "--cycles: must be within 1..100000"),
    ("uavmon", "export --planner tsp -o x.plan --max-items 0", "--max-items: must be at least 1"),
    ("uavmon", "export --planner mdp -o x.plan --train bad.csv", "bad.csv:3: column 'location-long'"),
    ("uavmon", "export --planner tsp -o a_file/x.plan", "--output: cannot write 'a_file/x.plan'"),
    # uavmon mission show / convert
    ("uavmon", "mission show missing.waypoints", "missing.waypoints: no such file"),
    ("uavmon", "mission show bad.waypoints", "bad.waypoints:3"),
    ("uavmon", "mission show short.waypoints", "short.waypoints:2"),
    ("uavmon", "mission show binary.waypoints", "binary.waypoints:1: not UTF-8 text"),
    ("uavmon", "mission show bad.plan", "bad.plan"),
    ("uavmon", "mission show notaplan.plan", "notaplan.plan"),
    ("uavmon", "mission show bad.kml", "bad.kml"),
    ("uavmon", "mission show bad.geojson", "bad.geojson"),
    ("uavmon", "mission show high.waypoints", "altitude 500 m above home is outside [0, 120] m"),
    ("uavmon", "mission show a_file", "unknown mission file extension"),
    ("uavmon", f"mission show {WAYPOINTS} --format xml", "--format: unknown format 'xml'"),
    ("uavmon", f"mission show {WAYPOINTS} --max-items -1", "--max-items: must be at least 1"),
    ("uavmon", f"mission convert {WAYPOINTS} out.gpx", "unknown mission file extension '.gpx'"),
    ("uavmon", f"mission convert {WAYPOINTS} out.plan --home north", "--home: expected LAT,LON"),
    ("uavmon", f"mission convert {WAYPOINTS} a_file/out.plan", "OUT: cannot write 'a_file/out.plan'"),
    ("uavmon", "mission convert bad.plan out.waypoints", "bad.plan"),
    ("uavmon", "mission teleport", "invalid choice: 'teleport'"),
    # uavmon mission upload / download: every link option, checked before any network
    ("uavmon", f"mission upload {WAYPOINTS}", "the following arguments are required: --connect"),
    ("uavmon", "mission upload bad.waypoints --connect " + NOWHERE, "bad.waypoints:3"),
    ("uavmon", "mission upload high.waypoints --connect " + NOWHERE, "altitude 500 m above home"),
    ("uavmon", f"mission upload {WAYPOINTS} --connect udpin:14550", "bad connection string 'udpin:14550'"),
    ("uavmon", f"mission upload {WAYPOINTS} --connect udpout:host:99999", "port 99999 out of range"),
    ("uavmon", f"mission upload {WAYPOINTS} --connect tcp:localhost", "missing ':PORT'"),
    ("uavmon", f"mission upload {WAYPOINTS} --connect /dev/ttyUSB0,fast", "baud rate 'fast'"),
    ("uavmon", f"mission upload {WAYPOINTS} --connect /dev/ttyNOPE9,57600",
     "--connect: there is no serial device '/dev/ttyNOPE9'"),
    ("uavmon", f"{UP} --timeout 0", "--timeout: '0' is out of range"),
    ("uavmon", f"{UP} --sysid 300", "--sysid: '300' is out of range"),
    ("uavmon", f"{UP} --target-system x",
     "--target-system: expected a whole number, got 'x'"),
    ("uavmon", f"{UP} --item-timeout 0",
     "--item-timeout: '0' is out of range"),
    ("uavmon", f"{UP} --retries -1", "--retries: '-1' is out of range"),
    ("uavmon", f"{UP} --max-retries lots", "--max-retries: expected a whole number, got 'lots'"),
    ("uavmon", f"{UP} --signing-key {KEY[:-2]}",
     "--signing-key: expected 64 hex digits (a 32-byte key), got 62"),
    ("uavmon", f"{UP} --signing-key {KEY[:-1]}g",
     "--signing-key: the key has a character that is not a hex digit at position 64"),
    ("uavmon", f"{UP} --signing-key-file junk.key",
     "--signing-key-file: 'junk.key' holds neither 64 hex digits"),
    ("uavmon", f"{UP} --signing-key-file missing.key",
     "--signing-key-file: cannot read 'missing.key'"),
    ("uavmon", f"{UP} --signing-key {KEY} --signing-key-file junk.key",
     "--signing-key and --signing-key-file: give one, not both"),
    ("uavmon", f"{UP} --tlog a_file/s.tlog",
     "--tlog: cannot write 'a_file/s.tlog'"),
    ("uavmon", f"{UP} --type geofence", "--type: expected one of"),
    ("uavmon", f"{UP} --type rally", "--type rally needs rally points"),
    ("uavmon", "mission download --connect " + NOWHERE, "the following arguments are required: -o/--output"),
    ("uavmon", f"{DOWN} -o a_file/x.plan", "--output: cannot write 'a_file/x.plan'"),
    ("uavmon", f"{DOWN} -o x.docx", "unknown mission file extension '.docx'"),
    ("uavmon", f"{DOWN} -o x.plan --home 100,0", "--home: latitude 100"),
    ("uavmon", f"{DOWN} -o x.plan --signing-key {KEY}zz", "--signing-key:"),
    # uavmon-fly (all before a mock starts or a link opens)
    ("uavmon-fly", "--hours 2", "give either --mock"),
    ("uavmon-fly", "--mock --autopilot inav",
     "--autopilot: expected ardupilot, px4 or arduplane, got 'inav'"),
    ("uavmon-fly", "--mock --speedup 0", "--speedup:"),
    ("uavmon-fly", "--mock --mock-faults loss=1.5", "--mock-faults loss: a rate must be within 0..1"),
    ("uavmon-fly", "--mock --mock-faults drop=0.1", "--mock-faults: expected NAME=VALUE"),
    ("uavmon-fly", f"--connect {NOWHERE} --mock-faults loss=0.1", "--mock-faults is for --mock"),
    ("uavmon-fly", "--mock --reconnect-timeout -1", "--reconnect-timeout:"),
    ("uavmon-fly", "--mock --json a_file/out.json", "--json: cannot write 'a_file/out.json'"),
    ("uavmon-fly", "--mock --signing-key 12", "--signing-key: expected 64 hex digits"),
    ("uavmon-fly", "--mock --signing-key-file junk.key", "--signing-key-file: 'junk.key' holds neither"),
    ("uavmon-fly", "--mock --dataset bad.csv", "bad.csv:3: column 'location-long'"),
    ("uavmon-fly", "--mock --planner astar", "--planner: unknown planner 'astar'"),
    ("uavmon-fly", "--mock --alt 150", "--alt: 150 m is above the altitude limit of 120 m"),
    ("uavmon-fly", "--mock --origin 95,0", "--origin: latitude 95"),
    ("uavmon-fly", "--mock --margin none", "--margin:"),
    ("uavmon-fly", f"--connect {NOWHERE} --tlog a_file/t.tlog", "--tlog: cannot write 'a_file/t.tlog'"),
    ("uavmon-fly", "--connect udpin:14550", "bad connection string 'udpin:14550'"),
    ("uavmon-fly", "--mock --wings 2", "unrecognized arguments: --wings 2"),
    # python -m sitl_mock
    ("sitl_mock", "--link serial:/dev/x:1", "--link: expected KIND:HOST:PORT"),
    ("sitl_mock", "--link udpout:127.0.0.1:0", "--link: udpout needs the ground station's real port"),
    ("sitl_mock", "--link udpin:127.0.0.1:port", "--link: port must be an integer, got 'port'"),
    ("sitl_mock", "--autopilot inav", "argument --autopilot: invalid choice: 'inav'"),
    ("sitl_mock", "--speedup 0", "argument --speedup: expected a positive number, got '0'"),
    ("sitl_mock", "--home 91,0,0", "--home: latitude 91"),
    ("sitl_mock", "--home 0,0", "--home: expected LAT,LON,ALT"),
    ("sitl_mock", "--home 0,0,high", "--home: altitude must be a number of metres, got 'high'"),
    ("sitl_mock", "--sysid 0", "argument --sysid: expected an integer 1..255, got '0'"),
    ("sitl_mock", "--signing-key zz", "--signing-key: the key has a character that is not a hex digit"),
    ("sitl_mock", "--signing-key-file junk.key", "--signing-key-file: 'junk.key' holds neither"),
    ("sitl_mock", f"--signing-key {KEY} --signing-key-file junk.key", "not allowed with argument"),
    ("sitl_mock", "--mission-store store.json", "--mission-store store.json: malformed mission item"),
    ("sitl_mock", "--mission-store bad.plan", "--mission-store bad.plan: not a mission store file"),
    ("sitl_mock", "--mission-store a_file/v.json", "--mission-store: cannot write 'a_file/v.json'"),
    ("sitl_mock", "--fence 0,0;1,1", "--fence: a polygon needs 3 or more LAT,LON vertices, got 2"),
    ("sitl_mock", "--fence 0,0;1,1;x,y", "--fence: expected LAT,LON"),
    ("sitl_mock", "--alt-limit -5", "argument --alt-limit: expected a positive number"),
    ("sitl_mock", "--max-stream-hz none", "argument --max-stream-hz: expected a number"),
    ("sitl_mock", "--wings 2", "unrecognized arguments: --wings 2"),
    # python -m sitl_mock.lossy_proxy
    ("sitl_mock.lossy_proxy", "--listen 127.0.0.1:0", "the following arguments are required: --to"),
    ("sitl_mock.lossy_proxy", "--to 127.0.0.1", "--to: expected HOST:PORT, got '127.0.0.1'"),
    ("sitl_mock.lossy_proxy", "--to 127.0.0.1:0", "--to: port 0 is outside 1..65535"),
    ("sitl_mock.lossy_proxy", "--to no.such.host.invalid:5", "--to: unknown host 'no.such.host.invalid'"),
    ("sitl_mock.lossy_proxy", f"{TO} --listen 127.0.0.1:x", "--listen: port must be an integer"),
    ("sitl_mock.lossy_proxy", f"{TO} --loss 1.5", "--loss: a rate must be within 0..1"),
    ("sitl_mock.lossy_proxy", f"{TO} --loss lots", "--loss: expected a rate such as 0.1 or 10%"),
    ("sitl_mock.lossy_proxy", f"{TO} --delay 1h", "--delay: expected a time such as 20ms"),
    ("sitl_mock.lossy_proxy", f"{TO} --forward loss=0.1,lag=5ms", "--forward: expected NAME=VALUE"),
    ("sitl_mock.lossy_proxy", f"{TO} --reverse duplicate=200%", "--reverse duplicate: a rate must"),
    ("sitl_mock.lossy_proxy", f"{TO} --seed -4", "--seed: -4 is outside 0..2147483647"),
    ("sitl_mock.lossy_proxy", f"{TO} --stats-every often", "--stats-every: expected a whole number"),
]


@pytest.fixture
def workdir(tmp_path, monkeypatch):
    write_inputs(tmp_path)
    monkeypatch.chdir(tmp_path)
    return tmp_path


def snapshot(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def run_main(command: str, argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = MAINS[command](argv)
        except SystemExit as exit_:
            code = exit_.code
    return int(code or 0), out.getvalue(), err.getvalue()


@pytest.mark.parametrize("command, args, expected", ROWS, ids=[f"{c} {a}"[:70] for c, a, _ in ROWS])
def test_bad_input_is_one_line_exit_2_and_writes_nothing(workdir, command, args, expected):
    before = snapshot(workdir)
    code, out, err = run_main(command, args.split())
    lines = err.strip().splitlines()
    assert code == 2, err
    assert len(lines) == 1 and "Traceback" not in err, err
    assert lines[0].startswith(f"{command}") and ": error: " in lines[0], err
    assert expected in lines[0], err
    assert KEY not in err and out == ""
    assert snapshot(workdir) == before


def test_help_still_works():
    for command, argv in [("uavmon", ["--help"]), ("uavmon", ["mission", "upload", "--help"]),
                          ("uavmon-fly", ["--help"]),
                          ("sitl_mock", ["--help"]), ("sitl_mock.lossy_proxy", ["--help"])]:
        code, out, err = run_main(command, argv)
        assert code == 0 and out.startswith("usage: ") and err == ""


@pytest.mark.slow
def test_the_real_entry_points_behave_the_same(workdir):
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO_ROOT), os.environ.get("PYTHONPATH", "")])}
    for module, prog, args in [
            ("uavmon", "uavmon", ["mission", "upload", "bad.waypoints", "--connect", NOWHERE]),
            ("uavmon", "uavmon tracks", ["tracks"]),
            ("uavmon.cli.fly", "uavmon-fly", ["--mock", "--mock-faults", "loss=2"]),
            ("sitl_mock", "sitl_mock", ["--speedup", "fast"]),
            ("sitl_mock.lossy_proxy", "sitl_mock.lossy_proxy", ["--to", "127.0.0.1:5", "--loss", "2"])]:
        done = subprocess.run([sys.executable, "-m", module, *args], cwd=workdir, env=env,
                              capture_output=True, text=True, timeout=30)
        assert done.returncode == 2 and done.stdout == ""
        assert len(done.stderr.strip().splitlines()) == 1 and "Traceback" not in done.stderr
        assert done.stderr.startswith(f"{prog}: error: "), done.stderr
