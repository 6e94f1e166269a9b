"""Recorded ground-station sessions: run them on a vehicle, keep what it answered, compare.

A transcript (JSON, one per session, under tests/fixtures/sitl/) is a list of steps. Each
step is what the ground station sent (message type and fields, or a wait for a state) and
the answer that matters: the mission-protocol messages up to the one that ends the step
(MISSION_REQUEST seq, MISSION_ACK result, MISSION_COUNT, read-back MISSION_ITEM_INT fields),
COMMAND_ACK result with the HEARTBEAT mode/armed after it, the STATUSTEXTs within the
answer window that the step's pattern selects, and along a flight the MISSION_CURRENT and
MISSION_ITEM_REACHED sequence. `tools/record_sitl.py` records steps on ArduPilot SITL;
`replay` runs the same steps on any vehicle (the mock, or a newer SITL) and `compare` says
where its answers differ from the recorded ones.

The script is fixed: the ground station sends the recorded messages whatever the vehicle
answers, so a divergence shows at the step it happens and the steps after it still run.
Windows are in vehicle seconds (divided by the vehicle's speedup for the wall clock) so the
firmware's 1 s re-request and 8 s upload timeout look the same at any speedup.

This lives beside the mock, not in tests/, because the recorder in tools/ runs it too and
tools must not import from tests/; it uses pymavlink only, none of the mock's own code, so
the mock is measured by something that shares nothing with it.
"""

from __future__ import annotations

import json
import math
import os
import re
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mavlink

FORMAT = 1
GCS_SYSID, GCS_COMPID = 255, 190
PROTOCOL_TYPES = ("MISSION_COUNT", "MISSION_REQUEST", "MISSION_REQUEST_INT", "MISSION_ITEM",
                  "MISSION_ITEM_INT", "MISSION_ACK")
ITEM_FIELDS = ("seq", "frame", "command", "current", "autocontinue", "param1", "param2", "param3", "param4",
               "x", "y", "z", "mission_type")
PREARM_CHECK = mavlink.MAV_SYS_STATUS_PREARM_CHECK
WAIT_TYPES = ("HEARTBEAT", "GPS_RAW_INT", "GLOBAL_POSITION_INT", "SYS_STATUS", "EKF_STATUS_REPORT",
              "MISSION_CURRENT", "MISSION_ITEM_REACHED")
COMMAND_TEXT_WINDOW_S = 1.0  # vehicle seconds after an ACK: its STATUSTEXT may come a tick later
MIN_WINDOW_WALL_S = 0.3  # a quiet window never shorter than this on the wall clock
DISARM_SETTLE_S = 1.0  # vehicle seconds listened for after the disarm
ANSWER_WALL_S = 5.0  # the most a step that expects an answer waits for it (wall seconds)


# ---- summaries of what the vehicle sent --------------------------------------------------

REQUESTS = ("MISSION_REQUEST", "MISSION_REQUEST_INT")


def _enum_name(enum: str, value: int) -> str:
    entry = mavlink.enums[enum].get(int(value))
    return entry.name if entry is not None else str(int(value))


def summary(msg: mavlink.MAVLink_message) -> dict[str, Any]:
    """The fields of a protocol message that a ground station acts on."""
    kind = msg.get_type()
    out: dict[str, Any] = {"type": kind}
    if kind == "MISSION_ACK":
        out.update(result=_enum_name("MAV_MISSION_RESULT", msg.type), mission_type=msg.mission_type)
    elif kind in ("MISSION_REQUEST", "MISSION_REQUEST_INT"):
        out.update(seq=msg.seq, mission_type=msg.mission_type)
    elif kind == "MISSION_COUNT":
        out.update(count=msg.count, mission_type=msg.mission_type)
    elif kind in ("MISSION_ITEM", "MISSION_ITEM_INT"):
        out.update({name: getattr(msg, name) for name in ITEM_FIELDS})
    return out


def _to_us(msg: mavlink.MAVLink_message) -> bool:
    target = getattr(msg, "target_system", 0)
    return target in (0, GCS_SYSID)


def mode_name(heartbeat: mavlink.MAVLink_message) -> str:
    return mavutil.mode_string_v10(heartbeat)


def armed(heartbeat: mavlink.MAVLink_message) -> bool:
    return bool(heartbeat.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)


def _dedup(values: Iterable[Any]) -> list[Any]:
    """Consecutive repeats collapsed: re-requests and 1 Hz reports count once."""
    out: list[Any] = []
    for value in values:
        if not out or out[-1] != value:
            out.append(value)
    return out


# ---- a ground station that runs steps ----------------------------------------------------

@dataclass
class Session:
    """One pymavlink link to a vehicle, driven step by step."""

    conn: Any
    speedup: float = 1.0
    target: tuple[int, int] = (1, 1)
    texts_seen: list[str] = field(default_factory=list)
    on_text: Callable[[str], None] | None = None
    _last_heartbeat_sent: float = 0.0
    last_heartbeat: mavlink.MAVLink_message | None = None
    # (step id, message type, seq) of every MISSION_CURRENT / MISSION_ITEM_REACHED, so a wait
    # can report a flight's progress from the step that started it (AUTO), not from its own start.
    progress: list[tuple[str, str, int]] = field(default_factory=list)
    step_id: str = ""
    outstanding_request: int | None = None  # the seq the vehicle last asked for in an upload
    # (wall, vehicle) seconds of the first and latest time_boot_ms heard: the speedup achieved.
    clock_first: tuple[float, float] | None = None
    clock_last: tuple[float, float] | None = None

    @classmethod
    def open(cls, connection: str, speedup: float, heartbeat_timeout_s: float = 60.0, **kw: Any) -> Session:
        conn = mavutil.mavlink_connection(connection, source_system=GCS_SYSID, source_component=GCS_COMPID,
                                          dialect="ardupilotmega", autoreconnect=False)
        session = cls(conn, speedup=speedup, **kw)
        hb = session.receive(["HEARTBEAT"], heartbeat_timeout_s,
                             where=lambda m: m.autopilot != mavlink.MAV_AUTOPILOT_INVALID)
        if hb is None:
            conn.close()
            raise ConnectionError(f"no heartbeat from a vehicle on {connection} in {heartbeat_timeout_s:g} s")
        session.target = (hb.get_srcSystem(), hb.get_srcComponent())
        # What MAVProxy asks for: every stream at 4 Hz (the firmware sends nothing else by default).
        conn.mav.request_data_stream_send(*session.target, mavlink.MAV_DATA_STREAM_ALL, 4, 1)
        return session

    def close(self) -> None:
        self.conn.close()

    def firmware(self) -> str | None:
        """AUTOPILOT_VERSION as "4.7.0-dev (git 1a2b3c4d)", asked for with REQUEST_MESSAGE."""
        self.conn.mav.command_long_send(*self.target, mavlink.MAV_CMD_REQUEST_MESSAGE, 0,
                                        mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION, 0, 0, 0, 0, 0, 0)
        msg = self.receive(["AUTOPILOT_VERSION"], ANSWER_WALL_S)
        if msg is None:
            return None
        v = msg.flight_sw_version
        kind = {0: "-dev", 64: "-alpha", 128: "-beta", 192: "-rc", 255: ""}.get(v & 0xFF, f"-{v & 0xFF}")
        git = bytes(msg.flight_custom_version).split(b"\0")[0].decode("ascii", "replace")
        return f"{v >> 24}.{(v >> 16) & 0xFF}.{(v >> 8) & 0xFF}{kind}" + (f" (git {git})" if git else "")

    def _pulse(self) -> None:
        if time.monotonic() - self._last_heartbeat_sent >= 1.0:
            self.conn.mav.heartbeat_send(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            self._last_heartbeat_sent = time.monotonic()

    def receive(self, types: Sequence[str], timeout_s: float,
                where: Callable[[mavlink.MAVLink_message], bool] | None = None,
                on_message: Callable[[mavlink.MAVLink_message], None] | None = None
                ) -> mavlink.MAVLink_message | None:
        """The first message of `types` (and `where`) within `timeout_s` wall seconds; every
        message read meanwhile goes to `on_message` and every STATUSTEXT to texts_seen."""
        deadline = time.monotonic() + timeout_s
        while True:
            self._pulse()
            left = deadline - time.monotonic()
            if left <= 0:
                return None
            msg = self.conn.recv_match(blocking=True, timeout=min(left, 0.2))
            if msg is None or msg.get_type() == "BAD_DATA":
                continue
            self._note(msg)
            if on_message is not None:
                on_message(msg)
            if msg.get_type() in types and (where is None or where(msg)):
                return msg

    def achieved_speedup(self) -> float | None:
        """Vehicle seconds per wall second between the first and the latest report heard."""
        if self.clock_first is None or self.clock_last is None or self.clock_last[0] <= self.clock_first[0]:
            return None
        return (self.clock_last[1] - self.clock_first[1]) / (self.clock_last[0] - self.clock_first[0])

    def _note(self, msg: mavlink.MAVLink_message) -> None:
        kind = msg.get_type()
        boot_ms = getattr(msg, "time_boot_ms", None)
        if boot_ms is not None and kind in ("ATTITUDE", "GLOBAL_POSITION_INT"):
            self.clock_last = (time.monotonic(), boot_ms / 1000.0)
            if self.clock_first is None:
                self.clock_first = self.clock_last
        if kind == "STATUSTEXT":
            self.texts_seen.append(msg.text)
            if self.on_text is not None:
                self.on_text(msg.text)
        elif kind == "HEARTBEAT" and msg.autopilot != mavlink.MAV_AUTOPILOT_INVALID:
            self.last_heartbeat = msg
        elif kind in ("MISSION_CURRENT", "MISSION_ITEM_REACHED"):
            self.progress.append((self.step_id, kind, msg.seq))

    def drain(self) -> None:
        """Drop what is already queued (late re-requests) so a step sees only its own answer."""
        while (msg := self.conn.recv_match(blocking=False)) is not None:
            self._note(msg)

    def wall(self, vehicle_s: float) -> float:
        return max(vehicle_s / self.speedup, MIN_WINDOW_WALL_S)

    def send(self, spec: dict[str, Any]) -> None:
        cls = getattr(mavlink, f"MAVLink_{spec['type'].lower()}_message")
        fields = dict(spec["fields"])
        for name in ("target_system", "target_component"):
            if name in cls.fieldnames and name not in fields:
                fields[name] = self.target[0] if name == "target_system" else self.target[1]
        self.conn.mav.send(cls(**{name: _from_json(fields[name]) for name in cls.fieldnames}))

    # ---- steps ---------------------------------------------------------------------------

    def run(self, step: dict[str, Any]) -> dict[str, Any]:
        """Send the step's message and collect the answer that matters."""
        self.drain()
        self.step_id = step["id"]
        start = len(self.texts_seen)
        if step.get("send"):
            self.send(step["send"])
        kind = step["expect"]
        if kind == "mission":
            answer = self._mission_answer(step)
        elif kind == "command":
            answer = self._command_answer(step)
        elif kind == "wait":
            answer = self._wait_answer(step)
        else:
            raise ValueError(f"step {step['id']}: unknown expect {kind!r}")
        pattern = re.compile(step.get("texts", r"(?!)"))
        answer["texts"] = sorted({t for t in self.texts_seen[start:] if pattern.search(t)})
        return answer

    def _mission_answer(self, step: dict[str, Any]) -> dict[str, Any]:
        until = tuple(step.get("until", ()))
        messages: list[dict[str, Any]] = []
        timeout = ANSWER_WALL_S if until else max(self.wall(step.get("window_s", 2.0)),
                                                   step.get("min_wall_s", 0.0))
        deadline = time.monotonic() + timeout
        crossing = self._request_this_item_answers(step)
        while (left := deadline - time.monotonic()) > 0:
            msg = self.receive(PROTOCOL_TYPES, left, where=_to_us)
            if msg is None:
                break
            if crossing is not None and msg.get_type() in REQUESTS and msg.seq == crossing:
                crossing = None  # the vehicle's resend of that request, crossing the item on the wire
                continue
            messages.append(summary(msg))
            if msg.get_type() in until:
                if msg.get_type() == "MISSION_ACK":  # its STATUSTEXT ("Only 0 items...") may trail it
                    self.receive((), self.wall(COMMAND_TEXT_WINDOW_S))
                break
        requests = [m["seq"] for m in messages if m["type"] in REQUESTS]
        self.outstanding_request = requests[-1] if requests else None
        return {"messages": _dedup(messages)}

    def _request_this_item_answers(self, step: dict[str, Any]) -> int | None:
        """The item a step sends, if it is the one the vehicle asked for last: a resend of that
        request (ArduPilot asks again about once a second) may already be on its way, and is
        not the answer to this item. One such request is skipped, a second one counts."""
        sent = step.get("send") or {}
        if sent.get("type") not in ("MISSION_ITEM", "MISSION_ITEM_INT"):
            return None
        seq = sent["fields"].get("seq")
        return seq if seq == self.outstanding_request else None

    def _command_answer(self, step: dict[str, Any]) -> dict[str, Any]:
        command = step["send"]["fields"]["command"]
        ack = self.receive(["COMMAND_ACK"], ANSWER_WALL_S, where=lambda m: m.command == command)
        hb = self.receive(["HEARTBEAT"], ANSWER_WALL_S,
                          where=lambda m: m.autopilot != mavlink.MAV_AUTOPILOT_INVALID)
        self.receive((), self.wall(COMMAND_TEXT_WINDOW_S))
        return {"result": None if ack is None else _enum_name("MAV_RESULT", ack.result),
                "mode": None if hb is None else mode_name(hb), "armed": None if hb is None else armed(hb)}

    def _wait_answer(self, step: dict[str, Any]) -> dict[str, Any]:
        until = step["until"]
        timeout = ANSWER_WALL_S + step.get("timeout_s", 120.0) / self.speedup
        state = _WaitState(step)
        self.receive(WAIT_TYPES, timeout, where=state.done, on_message=state.see)
        out: dict[str, Any] = {"reached": state.reached}
        if until == "disarmed":
            # ArduPilot's MISSION_CURRENT of the disarm follows its HEARTBEAT, in the same or
            # the next send slot: listen a moment longer so the progress log has it.
            self.receive((), self.wall(DISARM_SETTLE_S), on_message=state.see)
            since = step.get("progress_since", step["id"])
            first = next((i for i, e in enumerate(self.progress) if e[0] == since), len(self.progress))
            log = self.progress[first:]
            out.update(mission_current=_dedup(s for _, kind, s in log if kind == "MISSION_CURRENT"),
                       item_reached=_dedup(s for _, kind, s in log if kind == "MISSION_ITEM_REACHED"),
                       modes=_dedup(state.modes))
        return out


class _WaitState:
    """What a wait step watches: the condition, and the flight's progress on the way."""

    def __init__(self, step: dict[str, Any]) -> None:
        self.until = step["until"]
        self.alt_m = float(step.get("alt_m", 0.0))
        self.fix = 0
        self.position = False
        self.prearm_ok: bool | None = None
        self.ekf_ok: bool | None = None  # None: the vehicle sends no EKF_STATUS_REPORT
        self.rel_alt_m = 0.0
        self.reached = False
        self.modes: list[str] = []
        self.armed_now: bool | None = None

    def see(self, msg: mavlink.MAVLink_message) -> None:
        kind = msg.get_type()
        if kind == "GPS_RAW_INT":
            self.fix = msg.fix_type
        elif kind == "GLOBAL_POSITION_INT":
            self.position = msg.lat != 0 or msg.lon != 0
            self.rel_alt_m = msg.relative_alt / 1000.0
        elif kind == "SYS_STATUS" and msg.onboard_control_sensors_present & PREARM_CHECK:
            self.prearm_ok = bool(msg.onboard_control_sensors_health & PREARM_CHECK)
        elif kind == "EKF_STATUS_REPORT":
            flags = msg.flags
            self.ekf_ok = bool(flags & mavlink.EKF_POS_HORIZ_ABS) and not flags & mavlink.EKF_CONST_POS_MODE
        elif kind == "HEARTBEAT" and msg.autopilot != mavlink.MAV_AUTOPILOT_INVALID:
            self.modes.append(mode_name(msg))
            self.armed_now = armed(msg)

    def done(self, _msg: mavlink.MAVLink_message) -> bool:
        if self.until == "armable":
            # A 3-D fix, a position, SYS_STATUS saying pre-arm passes, and the EKF using GPS
            # (ArduCopter passes pre-arm a while before; arming then says "Need Position Estimate").
            self.reached = (self.fix >= 3 and self.position and self.prearm_ok is True
                            and self.ekf_ok is not False)
        elif self.until == "altitude":
            self.reached = self.rel_alt_m >= self.alt_m
        elif self.until == "disarmed":
            self.reached = self.armed_now is False
        else:
            raise ValueError(f"unknown wait condition {self.until!r}")
        return self.reached


# ---- JSON (NaN and infinities as strings, so the files are plain JSON) -------------------

def _to_json(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf")
    if isinstance(value, dict):
        return {k: _to_json(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_to_json(v) for v in value]
    return value


def _from_json(value: Any) -> Any:
    if value in ("nan", "inf", "-inf"):
        return float(value)
    return value


def write_transcript(path: Path, transcript: dict[str, Any]) -> None:
    """One step per line: small diffs when a session is recorded again."""
    head = {k: v for k, v in transcript.items() if k != "steps"}
    lines = [json.dumps(_to_json(step), separators=(",", ":"), allow_nan=False)
             for step in transcript["steps"]]
    text = json.dumps(_to_json(head), indent=1, allow_nan=False)[:-2]
    path.write_text(text + ',\n "steps": [\n' + ",\n".join(lines) + "\n ]\n}\n")


def read_transcript(path: Path) -> dict[str, Any]:
    data = json.loads(Path(path).read_text())
    if data.get("format") != FORMAT:
        raise ValueError(f"{path}: transcript format {data.get('format')!r}, expected {FORMAT}")
    return data


# ---- comparing ---------------------------------------------------------------------------

_MEASURED = re.compile(r"\d+\.\d+")  # a decimal in a STATUSTEXT is a measurement


def _same(a: Any, b: Any) -> bool:
    a, b = _from_json(a), _from_json(b)
    if isinstance(a, str) and isinstance(b, str):
        # "Takeoff complete at 40.56m" on one run of the firmware is 40.62m on the next: the
        # words and the indices must match, a measured quantity cannot.
        return _MEASURED.sub("#", a) == _MEASURED.sub("#", b)
    if isinstance(a, float) or isinstance(b, float):
        if not (isinstance(a, int | float) and isinstance(b, int | float)):
            return False
        if math.isnan(a) or math.isnan(b):
            return math.isnan(a) and math.isnan(b)
        return abs(a - b) <= 1e-6 * max(1.0, abs(a))  # float32 on the wire
    return a == b


# ArduPilot's mission item 0 is home, its GPS fix, which wanders by a few 1e-7° between runs
# (and ArduPlane re-saves it while disarmed): its position matches within this, 1e-6° (~0.1 m).
HOME_SLACK = {"MISSION_ITEM_INT": 10, "MISSION_ITEM": 1e-6}


def _home_moved_within_slack(recorded: dict, got: dict, key: str) -> bool:
    """Is `key` home's position, within the slack? (A different seq, type or mission type is a
    difference of its own, found at that key.)"""
    slack = HOME_SLACK.get(recorded.get("type")) if key in ("x", "y") else None
    if slack is None or recorded.get("seq") != 0 or recorded.get("mission_type", 0) != 0:
        return False
    a, b = recorded.get(key), got.get(key)
    return isinstance(a, int | float) and isinstance(b, int | float) and abs(a - b) <= slack


def differences(recorded: Any, got: Any, where: str = "answer") -> list[str]:
    """Every place `got` differs from `recorded`, e.g. `answer.messages[0].result: firmware
    'MAV_MISSION_ACCEPTED', here 'MAV_MISSION_ERROR'`."""
    recorded, got = _to_json(recorded), _to_json(got)
    if isinstance(recorded, dict) and isinstance(got, dict):
        out = []
        for key in list(recorded) + [k for k in got if k not in recorded]:
            if not _home_moved_within_slack(recorded, got, key):
                out += differences(recorded.get(key), got.get(key), f"{where}.{key}")
        return out
    if isinstance(recorded, list) and isinstance(got, list) and len(recorded) == len(got):
        return [d for i, (r, g) in enumerate(zip(recorded, got, strict=True))
                for d in differences(r, g, f"{where}[{i}]")]
    return [] if _same(recorded, got) else [f"{where}: firmware {recorded!r}, here {got!r}"]


@dataclass
class StepResult:
    id: str
    differences: list[str]
    answer: dict[str, Any]


def _path(where: str) -> list[str | int]:
    """`answer.messages[0].count` -> ["messages", 0, "count"] (below the answer)."""
    return [int(t) if t.isdigit() else t for t in re.findall(r"[^.\[\]]+", where)][1:]


def _accept_either(step: dict[str, Any], answer: dict[str, Any]) -> dict[str, Any]:
    """A step's `either` names fields the firmware itself answers one way or another by timing
    (e.g. ArduPlane re-saving home while disarmed turns an empty list's count 0 into 1); a value
    seen on the firmware there counts as the recorded one."""
    out = json.loads(json.dumps(_to_json(answer)))
    for where, allowed in step.get("either", {}).items():
        *head, last = _path(where)
        node: Any = out
        try:
            for key in head:
                node = node[key]
            if node[last] in allowed:
                recorded: Any = step["answer"]
                for key in [*head, last]:
                    recorded = recorded[key]
                node[last] = recorded
        except (KeyError, IndexError, TypeError):
            continue
    return out


def replay(transcript: dict[str, Any], session: Session) -> list[StepResult]:
    """Run every recorded step on `session`'s vehicle; one result per step, in order."""
    results = []
    for step in transcript["steps"]:
        answer = session.run(step)
        results.append(StepResult(step["id"], differences(step["answer"], _accept_either(step, answer)),
                                  answer))
    return results


# ---- the mock, started as a user starts it -----------------------------------------------

def mock_flavour(vehicle: str) -> str:
    """The mock flavour (`--autopilot`) that stands for a recorded vehicle."""
    return "arduplane" if vehicle == "plane" else "ardupilot"


# The firmware's boot as SITL shows it (EKF on GPS at 41.3 vehicle s, "not initialised" for the
# first seconds). Like SITL, the replayed mock boots when the ground station connects
# (--boot-on-connect), so the recorded "right after boot" steps land where they did.
FIRMWARE_BOOT = ("--ready-s", "41.3", "--boot-s", "5")


def _env_with_this_checkout() -> dict[str, str]:
    """The environment with this checkout first on PYTHONPATH: the mock started is this one,
    whichever Python runs the tests (one without the package installed finds it too)."""
    root = str(Path(__file__).resolve().parents[1])
    return {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in (root, os.environ.get("PYTHONPATH")) if p)}


def start_mock(flavour: str, speedup: float, home: str, cwd: Path | None = None,
               extra: tuple[str, ...] = ()) -> tuple[subprocess.Popen, str]:
    """`python -m sitl_mock` on TCP; the process and the `tcp:` string a GCS opens."""
    # Its stderr goes to a file (a pipe nobody reads could fill and stop it), read if it fails.
    with tempfile.TemporaryFile(mode="w+") as errors:
        mock = subprocess.Popen([sys.executable, "-m", "sitl_mock", "--autopilot", flavour, "--speedup",
                                 f"{speedup:g}", "--home", home, "--link", "tcpin:127.0.0.1:0",
                                 "--boot-on-connect", *extra],
                                cwd=cwd, env=_env_with_this_checkout(), stdout=subprocess.PIPE,
                                stderr=errors, text=True)
        line = mock.stdout.readline() if mock.stdout is not None else ""
        found = re.search(r"tcpin:127\.0\.0\.1:(\d+)", line)
        if not found:
            mock.kill()
            mock.wait()
            errors.seek(0)
            said = errors.read().strip()[-1500:]
            raise RuntimeError(f"the mock did not say where it listens: {line!r} (exit {mock.returncode}; "
                               f"stderr: {said or 'nothing'})")
    return mock, f"tcp:127.0.0.1:{found.group(1)}"


def stop_mock(mock: subprocess.Popen) -> None:
    if mock.poll() is None:
        mock.terminate()
        try:
            mock.wait(10)
        except subprocess.TimeoutExpired:
            mock.kill()
            mock.wait(10)


def replay_on_mock(transcript: dict[str, Any], cwd: Path | None = None) -> list[StepResult]:
    """Start the mock flavour matching the transcript's vehicle, replay, stop it."""
    home = ",".join(transcript["home"].split(",")[:3])
    flavour = mock_flavour(transcript["vehicle"])
    mock, connection = start_mock(flavour, transcript["speedup"], home, cwd,
                                  FIRMWARE_BOOT if flavour.startswith("ardu") else ())
    try:
        session = Session.open(connection, transcript["speedup"], heartbeat_timeout_s=20.0)
        try:
            return replay(transcript, session)
        finally:
            session.close()
    finally:
        stop_mock(mock)
