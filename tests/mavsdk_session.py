"""MAVSDK (v4 native binding) as a ground station flying one 12-item mission, recorded.

The same session runs against ArduCopter SITL and against the mock, so what MAVSDK sees
can be compared between them: connect, wait until healthy (global position, home,
armable), upload the mission with MissionRaw, arm, `Action.takeoff` (MAVSDK puts ArduCopter
in GUIDED for it; ArduCopter will not take off from the ground in AUTO), `MissionRaw.start_mission`
once at altitude, then every mission progress MAVSDK reports until the vehicle disarms after
landing, and the vehicle's next reports (ArduCopter resets its mission on disarm).

The record is plain data (JSON-able) so a firmware session can be saved as a fixture and
a mock session compared with it in CI.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import subprocess
import sys
import threading
from collections.abc import Callable, Iterator
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from mavsdk import ComponentType, Configuration, Mavsdk
from mavsdk.connection_result import ConnectionResult
from mavsdk.exceptions import MavsdkError
from mavsdk.plugins.action import Action
from mavsdk.plugins.mavlink_direct import MavlinkDirect, MavlinkMessage
from mavsdk.plugins.mission_raw import MissionItem as SdkItem
from mavsdk.plugins.mission_raw import MissionRaw
from mavsdk.plugins.telemetry import Telemetry

from uavmon.geo.network import NetworkArea
from uavmon.mission.builder import MissionOptions, build_mission
from uavmon.mission.items import CMD_NAV_WAYPOINT, FRAME_GLOBAL, MissionItem, encode_deg
from uavmon.model.grid import Grid

HOME = (0.29, 36.90, 1800.0)  # lat, lon, alt AMSL: where SITL and the mock are started
ALT_M = 20.0  # low, so climb and landing take little vehicle time
CELLS = (0, 1, 2, 6, 10, 9, 8, 4)  # eight cell centres of a 4 x 4 grid of 200 m cells
RATE_HZ = 4  # telemetry MAVSDK asks for, per stream
REPO_ROOT = Path(__file__).resolve().parents[1]


def mission_items(home: tuple[float, float, float] = HOME) -> list[SdkItem]:
    """ArduPilot's wire list: home at seq 0, then uavmon's own mission (takeoff, speed, 8
    waypoints, RTL) built by `build_mission` over a small network centred on home."""
    area = NetworkArea.at(Grid.square(4, 800.0), home[0], home[1])
    options = MissionOptions(alt_m=ALT_M, home_latlon=(home[0], home[1]), firmware="ardupilot")
    mission = build_mission(list(CELLS), area, options)
    home_item = MissionItem(0, FRAME_GLOBAL, CMD_NAV_WAYPOINT, x=encode_deg(home[0]), y=encode_deg(home[1]),
                            z=home[2])
    wire = [home_item, *mission.items]
    # MAVSDK refuses an upload without exactly one `current` item (CURRENT_INVALID).
    return [SdkItem(seq, item.frame, item.command, int(seq == 0), item.autocontinue, item.param1, item.param2,
                    item.param3, item.param4, item.x, item.y, item.z, int(item.mission_type))
            for seq, item in enumerate(wire)]


@dataclass
class Step:
    """One ground-station action and how it went (MAVSDK's own error text if it failed)."""

    name: str
    ok: bool
    error: str | None = None


@dataclass
class SessionRecord:
    """What MAVSDK observed; `progress` holds each distinct (current, total) in order."""

    steps: list[Step] = field(default_factory=list)
    progress: list[tuple[int, int]] = field(default_factory=list)
    modes: list[str] = field(default_factory=list)
    armed_at_end: bool | None = None
    texts: list[str] = field(default_factory=list)
    # The vehicle's own reports under MAVSDK's progress, in order: ["MISSION_CURRENT", seq]
    # (each change) and ["MISSION_ITEM_REACHED", seq] (each one); for explaining a difference.
    wire: list[list] = field(default_factory=list)

    def to_json(self) -> dict[str, Any]:
        data = asdict(self)
        data["progress"] = [list(p) for p in self.progress]
        return data

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> SessionRecord:
        return cls(steps=[Step(**s) for s in data["steps"]],
                   progress=[(int(c), int(t)) for c, t in data["progress"]],
                   modes=list(data.get("modes", [])), armed_at_end=data["armed_at_end"],
                   texts=list(data.get("texts", [])), wire=[list(w) for w in data.get("wire", [])])


class _Observer:
    """Collects MAVSDK's subscription callbacks (its own threads) and wakes waiters."""

    def __init__(self, record: SessionRecord) -> None:
        self.record = record
        self.cond = threading.Condition()
        self.health: Any = None
        self.armed: bool | None = None
        self.rel_alt_m: float | None = None
        self.disarmed_after_arming = False  # armed seen, then disarmed
        self.disarmed_after_flight = False  # airborne seen, then disarmed
        self._was_armed = False
        self._was_airborne = False
        self.mission_currents = 0  # MISSION_CURRENT messages seen
        self.currents_at_disarm: int | None = None
        self._last_current: int | None = None

    def on_progress(self, p: Any, _ud: Any) -> None:
        with self.cond:
            value = (int(p.current), int(p.total))
            if not self.record.progress or self.record.progress[-1] != value:
                self.record.progress.append(value)
            self.cond.notify_all()

    def on_mode(self, mode: Any, _ud: Any) -> None:
        with self.cond:
            name = getattr(mode, "name", str(mode))
            if not self.record.modes or self.record.modes[-1] != name:
                self.record.modes.append(name)
            self.cond.notify_all()

    def on_health(self, health: Any, _ud: Any) -> None:
        with self.cond:
            self.health = health
            self.cond.notify_all()

    def on_armed(self, armed: bool, _ud: Any) -> None:
        with self.cond:
            self.armed = bool(armed)
            self._was_armed = self._was_armed or self.armed
            if not armed and self._was_armed:
                self.disarmed_after_arming = True
            if not armed and self._was_airborne and not self.disarmed_after_flight:
                self.disarmed_after_flight = True
                self.currents_at_disarm = self.mission_currents
            self.cond.notify_all()

    def on_position(self, position: Any, _ud: Any) -> None:
        with self.cond:
            self.rel_alt_m = float(position.relative_altitude_m)
            if self.armed and self.rel_alt_m > 2.0:
                self._was_airborne = True
            self.cond.notify_all()

    def on_mission_current(self, msg: Any, _ud: Any) -> None:
        seq = int(json.loads(msg.fields_json)["seq"])
        with self.cond:
            self.mission_currents += 1
            if self._last_current != seq:
                self._last_current = seq
                self.record.wire.append(["MISSION_CURRENT", seq])
            self.cond.notify_all()

    def on_item_reached(self, msg: Any, _ud: Any) -> None:
        seq = int(json.loads(msg.fields_json)["seq"])
        with self.cond:
            self.record.wire.append(["MISSION_ITEM_REACHED", seq])

    def settled(self) -> bool:
        """Two MISSION_CURRENT since the disarm: MAVSDK has digested what the vehicle reports
        after it (ArduCopter resets its mission on disarm). MAVSDK reports only changes, so
        waiting on the progress callback itself could wait for nothing."""
        return self.currents_at_disarm is not None and self.mission_currents >= self.currents_at_disarm + 2

    def on_text(self, text: Any, _ud: Any) -> None:
        with self.cond:
            self.record.texts.append(str(text.text))

    def wait(self, predicate: Callable[[], bool], timeout_s: float) -> bool:
        with self.cond:
            return self.cond.wait_for(predicate, timeout_s)


def _healthy(health: Any) -> bool:
    return bool(health is not None and health.is_global_position_ok and health.is_home_position_ok
                and health.is_armable)


def mavsdk_url(address: str) -> str:
    """MAVSDK v4's spelling of `address`: it says `tcpout://` for a TCP client and `udpin://`
    for a UDP listener; the older `tcp://` / `udp://` and pymavlink's `tcp:H:P`, `udpin:H:P`,
    `udpout:H:P` are accepted too."""
    for old, new in (("tcp://", "tcpout://"), ("udp://", "udpin://"), ("tcp:", "tcpout://"),
                     ("udpin:", "udpin://"), ("udpout:", "udpout://")):
        if address.startswith(old) and not address.startswith(new):
            return new + address[len(old):]
    return address


def request_all_streams(direct: MavlinkDirect) -> None:
    """REQUEST_DATA_STREAM (all streams), as MAVProxy does: ArduPilot streams nothing but
    HEARTBEAT to a new GCS (its SRn_ rates are 0), and MAVSDK's `set_rate_health` is
    UNSUPPORTED there, so without this MAVSDK never sees SYS_STATUS or MISSION_CURRENT."""
    fields = {"target_system": 1, "target_component": 1, "req_stream_id": 0, "req_message_rate": RATE_HZ,
              "start_stop": 1}
    direct.send_message(MavlinkMessage("REQUEST_DATA_STREAM", 0, 0, 1, 1, json.dumps(fields)))


def _call(record: SessionRecord, name: str, action: Callable[[], object]) -> bool:
    try:
        action()
    except MavsdkError as error:
        result, origin = getattr(error, "result", None), getattr(error, "origin", "")
        text = f"{result.name} ({origin})" if result is not None else str(error)
        record.steps.append(Step(name, False, text))
        return False
    record.steps.append(Step(name, True))
    return True


def _waited(record: SessionRecord, name: str, ok: bool, why: Callable[[], str]) -> bool:
    record.steps.append(Step(name, ok, None if ok else why()))
    return ok


def run_session(address: str, items: list[SdkItem] | None = None, *, timeout_s: float = 300.0,
                check: Callable[[], None] = lambda: None) -> SessionRecord:
    """Fly `items` (default `mission_items()`) over `address` and return what MAVSDK saw.
    Stops at the first failed step. `timeout_s` bounds each wait (a failure bound, not a
    measurement); `check` is called between steps, e.g. to raise if SITL starved."""
    items = items if items is not None else mission_items()
    record = SessionRecord()
    observer = _Observer(record)
    sdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    try:
        url = mavsdk_url(address)
        result = sdk.add_any_connection(url)
        system = sdk.first_autopilot(timeout_s) if result == ConnectionResult.SUCCESS else None
        why = (f"no autopilot on {url} within {timeout_s:g} s" if result == ConnectionResult.SUCCESS
               else f"{result.name} ({url})")
        if not _waited(record, "connect", system is not None, lambda: why):
            return record
        telemetry, action, mission_raw = Telemetry(system), Action(system), MissionRaw(system)
        direct = MavlinkDirect(system)
        telemetry.subscribe_health(observer.on_health)
        telemetry.subscribe_armed(observer.on_armed)
        telemetry.subscribe_position(observer.on_position)
        telemetry.subscribe_flight_mode(observer.on_mode)
        telemetry.subscribe_status_text(observer.on_text)
        mission_raw.subscribe_mission_progress(observer.on_progress)
        direct.subscribe_message("MISSION_CURRENT", observer.on_mission_current)
        direct.subscribe_message("MISSION_ITEM_REACHED", observer.on_item_reached)
        total = len(items)
        steps: list[Callable[[], bool]] = [
            # ArduPilot streams nothing but HEARTBEAT until a GCS asks (its SRn_ rates are 0).
            lambda: _call(record, "request_streams", lambda: request_all_streams(direct)),
            lambda: _waited(record, "healthy", observer.wait(lambda: _healthy(observer.health), timeout_s),
                            lambda: f"health stayed {observer.health}"),
            lambda: _call(record, "upload_mission", lambda: mission_raw.upload_mission(items)),
            lambda: _call(record, "set_takeoff_altitude", lambda: action.set_takeoff_altitude(ALT_M)),
            lambda: _call(record, "arm", action.arm),
            lambda: _call(record, "takeoff", action.takeoff),
            lambda: _waited(record, "climbed", observer.wait(
                lambda: (observer.rel_alt_m or 0.0) >= ALT_M - 1.0 or observer.disarmed_after_arming,
                timeout_s) and not observer.disarmed_after_arming,
                lambda: f"relative altitude {observer.rel_alt_m}, disarmed {observer.disarmed_after_arming}"),
            lambda: _call(record, "start_mission", mission_raw.start_mission),
            lambda: _waited(record, "disarmed_after_landing", observer.wait(
                lambda: observer.disarmed_after_flight, timeout_s), lambda: f"last progress "
                f"{record.progress[-1:]}, of {total}; armed {observer.armed}"),
            lambda: _waited(record, "settled_after_disarm", observer.wait(observer.settled, timeout_s),
                            lambda: f"{observer.mission_currents} MISSION_CURRENT, "
                                    f"{observer.currents_at_disarm} at the disarm"),
        ]
        for run_step in steps:
            check()
            if not run_step():
                break
        with observer.cond:
            record.armed_at_end = observer.armed
        return record
    finally:
        sdk.destroy()


# ---- the vehicles ------------------------------------------------------------------------

@contextlib.contextmanager
def running_mock(speedup: float = 20.0, *extra: str) -> Iterator[str]:
    """`python -m sitl_mock` (ArduPilot flavour, `extra` options) as a user starts it,
    listening on TCP; yields the address MAVSDK opens."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO_ROOT), os.environ.get("PYTHONPATH", "")])}
    home = ",".join(f"{v:g}" for v in HOME)
    verbose = bool(os.environ.get("MOCK_VERBOSE"))  # the mock's STATUSTEXT on stderr, for a human
    mock = subprocess.Popen([sys.executable, "-m", "sitl_mock", "--autopilot", "ardupilot", "--speedup",
                             f"{speedup:g}", "--home", home, "--link", "tcpin:127.0.0.1:0",
                             *extra, *(["--verbose"] if verbose else [])], cwd=REPO_ROOT, env=env,
                            stdout=subprocess.PIPE, stderr=None if verbose else subprocess.DEVNULL, text=True)
    try:
        assert mock.stdout is not None
        line = mock.stdout.readline()
        found = re.search(r"tcpin:127\.0\.0\.1:(\d+)", line)
        if not found:
            raise RuntimeError(f"the mock did not say where it listens: {line!r}")
        yield f"tcpout://127.0.0.1:{found.group(1)}"
    finally:
        if mock.poll() is None:
            mock.terminate()
            mock.wait(10)
