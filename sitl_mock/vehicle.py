"""The mock vehicle: links, modes, arming, the mission on board, failsafes and telemetry.

One thread runs an event loop: read what arrived on any link, act on it, fire the flight
events that are due on the simulated clock, run protocol timers, send the telemetry that is
due. Tests and `uavmon-fly --mock` use it in-process; `python -m sitl_mock` wraps it in a CLI.
Everything a test may read (mode, armed, position, the lists on board, the simulated time) is
exposed read-only and taken under the same lock the loop holds while it changes state.
"""

from __future__ import annotations

import math
import select
import threading
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from sitl_mock import commands, fence, signing
from sitl_mock.clock import SimClock, Timer
from sitl_mock.flavour import (
    BEHAVIOUR_HOLD,
    BEHAVIOUR_LAND,
    BEHAVIOUR_MISSION,
    BEHAVIOUR_RTL,
    BEHAVIOUR_TAKEOFF,
    FLAVOURS,
    ID_HEARTBEAT,
    ID_MISSION_CURRENT,
    MAV_RESULT_ACCEPTED,
    MAV_RESULT_DENIED,
    MAV_RESULT_FAILED,
    MAV_RESULT_TEMPORARILY_REJECTED,
    MAV_RESULT_UNSUPPORTED,
    Flavour,
)
from sitl_mock.flight import Flight, Performance
from sitl_mock.kinematics import Vec3, hold
from sitl_mock.mission_protocol import SEV_CRITICAL, SEV_INFO, SEV_WARNING, MissionProtocol
from sitl_mock.mission_runner import (
    MISSION_STATE_COMPLETE,
    MISSION_STATE_NOT_STARTED,
    MissionRunner,
    RunnerEvents,
)
from sitl_mock.mission_store import MissionStore
from sitl_mock.params import ParamTable
from sitl_mock.telemetry import (
    DATA_STREAM_ALL,
    DATA_STREAM_GROUPS,
    DEFAULT_INTERVAL_HZ,
    STREAMABLE,
    Snapshot,
    StreamTable,
    build,
)
from sitl_mock.transport import Link, Peer, open_link, parse_connection
from uavmon.errors import BadInput
from uavmon.geo.frame import DEFAULT_ORIGIN, LocalFrame
from uavmon.mavlink.wire import mavlink
from uavmon.mission.items import FRAME_GLOBAL, FRAME_GLOBAL_INT, MissionItem, MissionType

DEFAULT_HOME: tuple[float, float, float] = (DEFAULT_ORIGIN[0], DEFAULT_ORIGIN[1], 1800.0)
MAV_TYPE_QUADROTOR = 2
MAV_TYPE_GCS = 6
COMPID_AUTOPILOT = 1
MAV_STATE_BOOT, MAV_STATE_STANDBY, MAV_STATE_ACTIVE, MAV_STATE_CRITICAL = 1, 3, 4, 5
FLAG_CUSTOM, FLAG_AUTO, FLAG_GUIDED, FLAG_STABILIZE, FLAG_MANUAL_INPUT, FLAG_ARMED = 1, 4, 8, 16, 64, 128
ABSOLUTE_FRAMES = (FRAME_GLOBAL, FRAME_GLOBAL_INT)
LOOP_MAX_SLEEP_S = 0.05
REJECT_TEXT_INTERVAL_S = 1.0


@dataclass(frozen=True)
class Timing:
    """Wall-clock floors for timers that wait on a ground station (see `sitl_mock.clock`)."""

    rerequest_floor_s: float = 0.2
    transfer_timeout_floor_s: float = 3.0
    failsafe_floor_s: float = 3.0
    disarm_floor_s: float = 10.0
    max_stream_hz: float = 100.0
    max_heartbeat_hz: float = 10.0


class MockVehicle:
    """A simulated ArduCopter or PX4 multicopter that ground stations fly over MAVLink."""

    def __init__(self, links: Sequence[str] = ("udpin:127.0.0.1:0",), autopilot: str = "px4",
                 speedup: float = 1.0, home: tuple[float, float, float] = DEFAULT_HOME, sysid: int = 1,
                 signing_key: bytes | None = None, fence_polygon: Sequence[tuple[float, float]] | None = None,
                 alt_limit_m: float | None = None, mission_store: str | None = None,
                 truncating_upload: bool = False, gcs_failsafe: bool = True,
                 prearm_s: float | None = None, timing: Timing = Timing(),
                 on_text: Callable[[str], None] | None = None) -> None:
        if autopilot not in FLAVOURS:
            raise BadInput(f"--autopilot: expected one of {', '.join(FLAVOURS)}, got {autopilot!r}")
        if not 1 <= sysid <= 255:
            raise BadInput(f"--sysid: expected 1..255, got {sysid}")
        if not (speedup > 0 and math.isfinite(speedup)):
            raise BadInput(f"--speedup: expected a positive number, got {speedup}")
        if signing_key is not None and len(signing_key) != 32:
            raise BadInput("--signing-key: a signing key is 32 bytes")
        if not links:
            raise BadInput("--link: at least one link is needed")
        self.flavour: Flavour = FLAVOURS[autopilot]
        self.sysid = sysid
        self.home = home
        self.frame = LocalFrame(home[0], home[1])
        self.clock = SimClock(speedup)
        self.timing = timing
        self.alt_limit_m = alt_limit_m
        self.gcs_failsafe = gcs_failsafe
        self.prearm_s = self.flavour.prearm_s if prearm_s is None else prearm_s
        self.on_text = on_text
        self._key = signing_key
        self._lock = threading.RLock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._loop_error: BaseException | None = None

        self.params = ParamTable(self.flavour, sysid)
        self.flight = Flight(Performance(self.flavour.cruise_speed_ms, self.flavour.climb_speed_ms,
                                         self.flavour.descent_speed_ms))
        self.mode = self.flavour.boot_mode
        self.armed = False
        self.auto_armed = False  # ArduCopter: the mission may leave the ground
        self.in_failsafe = False
        self._gcs_seen = False
        self._fixed_zones = ([fence.Zone(True, polygon=tuple(self._en_of(*p) for p in fence_polygon))]
                             if fence_polygon else [])
        self._zones: list[fence.Zone] = list(self._fixed_zones)
        self._enu_cache: dict[tuple[int, int, int, float], Vec3] = {}
        self._reached_repeats: list[list[int]] = []  # PX4: [seq, repeats left]
        self._next_reached_repeat = math.inf
        self._reject_text_at: dict[tuple, float] = {}
        self._failsafe_timer = Timer(self.clock, self.flavour.gcs_failsafe_s, timing.failsafe_floor_s)
        self._failsafe_action_timer = Timer(self.clock, self.flavour.gcs_failsafe_hold_s,
                                            timing.failsafe_floor_s)
        self._disarm_timer = Timer(self.clock, 10.0, timing.disarm_floor_s)
        self.counters = {"bad_frames": 0, "rejected_unsigned": 0, "messages": 0}
        self.after_ack: list[Callable[[], object]] = []
        self.reached_log: list[tuple[int, float]] = []  # (seq, simulated time) of every item reached

        self.store = MissionStore(mission_store, autopilot=self.flavour.name)
        self.protocol = MissionProtocol(self, self.store, truncating_upload=truncating_upload,
                                        rerequest_floor_s=timing.rerequest_floor_s,
                                        timeout_floor_s=timing.transfer_timeout_floor_s)
        self.runner = MissionRunner(self.flight, self.flavour, self._item_enu, RunnerEvents(
            reached=self._on_reached, current_changed=self._on_current_changed,
            completed=self._on_mission_complete, touched_down=self._on_touchdown,
            rtl_params=self._rtl_params))
        self.runner.set_items(self.store.items(MissionType.MISSION))
        self._rebuild_zones()
        if self.store.current_seq and self.store.current_seq < len(self.runner.items):
            self.runner.current = self.store.current_seq

        endpoints = [parse_connection(text) for text in links]
        self.links: list[Link] = []
        self.streams: dict[int, StreamTable] = {}
        self._heartbeat_next = 0.0
        self._heartbeat_wall = -math.inf
        try:
            for index, endpoint in enumerate(endpoints):
                link = open_link(endpoint, index, self._codec_factory(index))
                self.links.append(link)
                table = StreamTable(timing.max_stream_hz)
                for msg_id, hz in self.flavour.streams_at_boot.items():
                    table.set_rate(msg_id, hz, 0.0)
                self.streams[index] = table
        except BaseException:
            self._close_links()
            raise

    # ================================================================== lifecycle
    def start(self) -> MockVehicle:
        if self._thread is not None:
            return self
        self._thread = threading.Thread(target=self._run, name=f"sitl_mock-{self.flavour.name}", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
            self._thread = None
        self._close_links()

    def __enter__(self) -> MockVehicle:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def _close_links(self) -> None:
        for link in getattr(self, "links", []):
            link.close()

    @property
    def addresses(self) -> list[str]:
        """Where each link really listens or sends, e.g. `udpin:127.0.0.1:40123`."""
        return [link.describe() for link in self.links]

    def port(self, index: int = 0) -> int:
        return self.links[index].address[1]

    # ================================================================== read-only views
    def mission_items(self, mission_type: int = MissionType.MISSION) -> list[MissionItem]:
        with self._lock:
            return list(self.store.items(mission_type))

    @property
    def sim_time(self) -> float:
        return self.clock.now()

    def position(self) -> tuple[float, float, float]:
        """(lat, lon, altitude above home in metres) now."""
        with self._lock:
            e, n, up = self.flight.position(self.clock.now())
        lat, lon = self.frame.to_latlon(e, n)
        return float(lat), float(lon), float(up)

    def position_enu(self) -> Vec3:
        with self._lock:
            return self.flight.position(self.clock.now())

    @property
    def mission_current(self) -> int:
        with self._lock:
            return self.runner.current

    @property
    def mission_state(self) -> int:
        with self._lock:
            return self.runner.state

    @property
    def landed(self) -> bool:
        with self._lock:
            return self.flight.landed

    def wait_for(self, predicate: Callable[[MockVehicle], bool], timeout_s: float = 10.0) -> bool:
        """Poll `predicate(self)` until true or `timeout_s` wall seconds pass (for tests)."""
        deadline = self.clock.wall() + timeout_s
        while self.clock.wall() < deadline:
            if predicate(self):
                return True
            self._stop.wait(0.01)
        return predicate(self)

    # ================================================================== event loop
    def _run(self) -> None:
        try:
            while not self._stop.is_set():
                self._wait_for_io()
                with self._lock:
                    self._tick()
        except BaseException as exc:
            self._loop_error = exc
            raise

    @property
    def loop_error(self) -> BaseException | None:
        return self._loop_error

    def _wait_for_io(self) -> None:
        readers: list = []
        writers: list = []
        owner: dict[int, Link] = {}
        for link in self.links:
            for sock in link.read_sockets():
                readers.append(sock)
                owner[sock.fileno()] = link
            for sock in link.write_sockets():
                writers.append(sock)
                owner[sock.fileno()] = link
        timeout = min(max(self._next_wakeup() - self.clock.wall(), 0.0), LOOP_MAX_SLEEP_S)
        try:
            readable, writable, _ = select.select(readers, writers, [], timeout)
        except (OSError, ValueError):
            return  # a socket closed under us; the next round rebuilds the lists
        now = self.clock.wall()
        for sock in writable:
            link = owner.get(sock.fileno())
            if link is not None:
                link.on_writable(sock)
        for sock in readable:
            link = owner.get(sock.fileno())
            if link is None:
                continue
            for peer, data in link.on_readable(sock, now):
                with self._lock:
                    self._receive(peer, data)

    def _next_wakeup(self) -> float:
        due = [self.clock.wall_of(self.flight.next_event_t), self.protocol.next_wall_due(),
               self.clock.wall_of(self._heartbeat_next) if self.links else math.inf,
               self._failsafe_timer.wall_due(), self._failsafe_action_timer.wall_due(),
               self._disarm_timer.wall_due(), self.clock.wall_of(self._next_reached_repeat)]
        due.extend(table.next_wall_due(self.clock.wall_of) for table in self.streams.values())
        return min(due)

    def _tick(self) -> None:
        now = self.clock.now()
        self.flight.advance(now)
        self._update_auto_state(now)
        self.protocol.update()
        self._check_failsafe(now)
        self._check_auto_disarm(now)
        self._send_reached_repeats(now)
        self._send_streams(now)
        wall = self.clock.wall()
        for link in self.links:
            link.housekeeping(wall)

    # ================================================================== receiving
    def _codec_factory(self, link_index: int) -> Callable[[], mavlink.MAVLink]:
        def make() -> mavlink.MAVLink:
            return signing.make_codec(self.sysid, COMPID_AUTOPILOT, self._key, link_index)
        return make

    def _receive(self, peer: Peer, data: bytes) -> None:
        try:
            messages = peer.codec.parse_buffer(data) or []
        except Exception:
            self.counters["bad_frames"] += 1
            peer.codec.buf = bytearray()
            peer.codec.buf_index = 0
            peer.codec.expected_length = mavlink.HEADER_LEN_V1 + 2
            return
        for msg in messages:
            if msg.get_msgId() < 0:  # BAD_DATA or UNKNOWN
                self.counters["bad_frames"] += 1
                continue
            self.counters["messages"] += 1
            try:
                self._dispatch(peer, msg)
            except (ValueError, OverflowError, TypeError, KeyError, IndexError):
                self.counters["bad_frames"] += 1  # well-formed frame, nonsense values

    def _dispatch(self, peer: Peer, msg: mavlink.MAVLink_message) -> None:
        msg_id = msg.get_msgId()
        authorised = signing.is_authorised(peer.codec, msg)
        if msg_id == mavlink.MAVLINK_MSG_ID_HEARTBEAT:
            self._on_gcs_heartbeat(msg, trusted=authorised and (self._key is None or msg.get_signed()))
            return
        if not authorised:
            self._reject_unsigned(peer, msg)
            return
        target = getattr(msg, "target_system", None)
        if target not in (None, 0, self.sysid):
            return
        if self.protocol.handles(msg_id):
            self.protocol.handle(peer, msg)
        elif msg_id in (mavlink.MAVLINK_MSG_ID_COMMAND_LONG, mavlink.MAVLINK_MSG_ID_COMMAND_INT):
            if getattr(msg, "target_component", 0) in (0, COMPID_AUTOPILOT):
                commands.handle_command(self, peer, msg)
        elif msg_id == mavlink.MAVLINK_MSG_ID_SET_MODE:
            self.set_mode_number(msg.custom_mode)
        elif msg_id == mavlink.MAVLINK_MSG_ID_MISSION_SET_CURRENT:
            self.set_mission_current(msg.seq)
        elif msg_id == mavlink.MAVLINK_MSG_ID_REQUEST_DATA_STREAM:
            self._request_data_stream(peer, msg)
        elif msg_id in (mavlink.MAVLINK_MSG_ID_PARAM_REQUEST_LIST, mavlink.MAVLINK_MSG_ID_PARAM_REQUEST_READ,
                        mavlink.MAVLINK_MSG_ID_PARAM_SET):
            self._on_param(peer, msg)
        elif msg_id == mavlink.MAVLINK_MSG_ID_SET_POSITION_TARGET_GLOBAL_INT:
            self._on_position_target(msg)

    def _reject_unsigned(self, peer: Peer, msg: mavlink.MAVLink_message) -> None:
        """Drop it, and tell that sender why (at most once a second per sender)."""
        self.counters["rejected_unsigned"] += 1
        wall = self.clock.wall()
        sender = (peer.link.index, peer.address, msg.get_srcSystem())
        if wall - self._reject_text_at.get(sender, -math.inf) < REJECT_TEXT_INTERVAL_S:
            return
        self._reject_text_at[sender] = wall
        how = "badly signed" if signing.was_signed_attempt(msg) else "unsigned"
        self.statustext(f"Rejected {how} {msg.get_type()}: signing is required", SEV_WARNING)

    def _on_gcs_heartbeat(self, msg: mavlink.MAVLink_message, trusted: bool) -> None:
        if msg.type != MAV_TYPE_GCS or not trusted:
            return
        self._gcs_seen = True
        self._failsafe_timer.start()
        if self.in_failsafe:
            self.in_failsafe = False
            self._failsafe_action_timer.stop()
            self.statustext("GCS Failsafe Cleared" if self.flavour.name == "ardupilot"
                            else "Data link regained", SEV_INFO)

    # ================================================================== sending
    def send(self, peer: Peer, msg: mavlink.MAVLink_message) -> None:
        try:
            data = msg.pack(peer.codec)
        except Exception:
            self.counters["bad_frames"] += 1
            return
        peer.codec.seq = (peer.codec.seq + 1) % 256
        peer.link.send(peer, data)

    def broadcast(self, msg: mavlink.MAVLink_message, links: Iterable[Link] | None = None) -> None:
        for link in (self.links if links is None else links):
            for peer in list(link.peers):
                self.send(peer, msg)

    def statustext(self, text: str, severity: int = SEV_INFO) -> None:
        if self.on_text is not None:
            self.on_text(text)
        self.broadcast(mavlink.MAVLink_statustext_message(severity, text.encode("ascii", "replace")[:50]))

    def streams_for(self, peer: Peer) -> StreamTable:
        return self.streams[peer.link.index]

    def _send_streams(self, now: float) -> None:
        wall = self.clock.wall()
        snap: Snapshot | None = None
        if now >= self._heartbeat_next and wall - self._heartbeat_wall >= 1.0 / self.timing.max_heartbeat_hz:
            self._heartbeat_next = max(self._heartbeat_next + 1.0, now - 1.0)
            if self._heartbeat_next <= now:
                self._heartbeat_next = now + 1.0
            self._heartbeat_wall = wall
            snap = self.snapshot()
            self.broadcast(build(ID_HEARTBEAT, snap))
        for link in self.links:
            due = self.streams[link.index].due(now, wall)
            if not due or not link.peers:
                continue
            snap = snap or self.snapshot()
            for msg_id in due:
                msg = build(msg_id, snap)
                if msg is not None:
                    self.broadcast(msg, [link])

    def send_message_now(self, peer: Peer, msg_id: int) -> bool:
        if msg_id == mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION:
            self.send(peer, self._autopilot_version())
            return True
        msg = build(msg_id, self.snapshot())
        if msg is None:
            return False
        self.send(peer, msg)
        return True

    def _autopilot_version(self) -> mavlink.MAVLink_message:
        version = (4 << 24) | (5 << 16) | (7 << 8) | 255 if self.flavour.name == "ardupilot" else \
            (1 << 24) | (14 << 16) | (3 << 8) | 255
        vendor, product = (0x1209, 0x5741) if self.flavour.name == "ardupilot" else (0x26AC, 0x0011)
        return mavlink.MAVLink_autopilot_version_message(
            self.flavour.capabilities, version, 0, 0, 0, list(b"5afe17a1"), [0] * 8, [0] * 8,
            vendor, product, 0x4D4F434B00000000 | self.sysid)

    def snapshot(self) -> Snapshot:
        now = self.clock.now()
        e, n, up = self.flight.position(now)
        ve, vn, vu = self.flight.velocity(now)
        lat, lon = self.frame.to_latlon(e, n)
        heading = self.flight.heading_deg()
        if heading is not None:
            self._last_heading = heading
        total, seq = self._mission_progress_numbers()
        return Snapshot(
            time_boot_ms=self.clock.time_boot_ms(now), unix_usec=self.clock.unix_usec(now),
            lat_e7=round(float(lat) * 1e7), lon_e7=round(float(lon) * 1e7),
            alt_amsl_m=self.home[2] + up, rel_alt_m=up, vel_ned=(vn, ve, -vu),
            heading_deg=getattr(self, "_last_heading", 0.0), armed=self.armed,
            custom_mode=self.flavour.modes[self.mode], base_mode=self._base_mode(),
            system_status=self._system_status(), landed_state=self.flight.landed_state(),
            mission_seq=seq, mission_total=total, mission_state=self.runner.state,
            in_mission_mode=self._behaviour() == BEHAVIOUR_MISSION,
            home_lat_e7=round(self.home[0] * 1e7), home_lon_e7=round(self.home[1] * 1e7),
            home_alt_m=self.home[2], healthy=self._ekf_ready(), mav_type=MAV_TYPE_QUADROTOR,
            autopilot=self.flavour.autopilot)

    def _mission_progress_numbers(self) -> tuple[int, int]:
        count = len(self.runner.items)
        if self.flavour.home_at_seq0:
            return max(count - 1, 0), self.runner.current if count > 1 else 0
        return (count if count > 0 else 65535), self.runner.current

    def _base_mode(self) -> int:
        flags = FLAG_CUSTOM | FLAG_STABILIZE
        if self.flavour.name == "ardupilot":
            flags |= FLAG_MANUAL_INPUT
        if self._behaviour() != BEHAVIOUR_HOLD or self.mode.startswith("AUTO") or self.mode == "GUIDED":
            flags |= FLAG_GUIDED | (FLAG_AUTO if self.flavour.name == "px4" else 0)
        if self.armed:
            flags |= FLAG_ARMED
        return flags

    def _system_status(self) -> int:
        if not self._ekf_ready():
            return MAV_STATE_BOOT if self.flavour.name == "px4" else MAV_STATE_STANDBY
        if self.in_failsafe:
            return MAV_STATE_CRITICAL
        return MAV_STATE_ACTIVE if self.armed else MAV_STATE_STANDBY

    # ================================================================== streams & params
    def set_message_interval(self, peer: Peer, msg_id: int, interval_us: float) -> int:
        if msg_id not in STREAMABLE:
            return MAV_RESULT_UNSUPPORTED if msg_id != ID_HEARTBEAT else MAV_RESULT_ACCEPTED
        table = self.streams_for(peer)
        if interval_us < 0:
            table.set_rate(msg_id, 0.0, self.clock.now())
        elif interval_us == 0:
            table.set_rate(msg_id, DEFAULT_INTERVAL_HZ[msg_id], self.clock.now())
        else:
            table.set_rate(msg_id, 1e6 / interval_us, self.clock.now())
        return MAV_RESULT_ACCEPTED

    def request_message(self, peer: Peer, msg_id: int) -> int:
        """Queue `msg_id` to follow the COMMAND_ACK (UNSUPPORTED when the mock has no such message)."""
        if msg_id != mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION and msg_id not in STREAMABLE | {ID_HEARTBEAT}:
            return MAV_RESULT_UNSUPPORTED
        self.after_ack.append(lambda: self.send_message_now(peer, msg_id))
        return MAV_RESULT_ACCEPTED

    def _request_data_stream(self, peer: Peer, msg: mavlink.MAVLink_message) -> None:
        groups = list(DATA_STREAM_GROUPS) if msg.req_stream_id == DATA_STREAM_ALL else [msg.req_stream_id]
        rate = float(msg.req_message_rate) if msg.start_stop else 0.0
        table = self.streams_for(peer)
        for group in groups:
            for msg_id in DATA_STREAM_GROUPS.get(group, ()):
                table.set_rate(msg_id, rate, self.clock.now())

    def _on_param(self, peer: Peer, msg: mavlink.MAVLink_message) -> None:
        table = self.params
        msg_id = msg.get_msgId()
        if msg_id == mavlink.MAVLINK_MSG_ID_PARAM_REQUEST_LIST:
            for i in range(len(table.order)):
                self._send_param(peer, i)
            return
        raw = msg.param_id
        name = (raw.decode("ascii", "replace") if isinstance(raw, bytes) else str(raw)).rstrip("\x00")
        if msg_id == mavlink.MAVLINK_MSG_ID_PARAM_REQUEST_READ:
            index = msg.param_index
            if index < 0:
                index = table.order.index(name) if name in table.params else -1
            if table.by_index(index) is not None:
                self._send_param(peer, index)
            return
        if name not in table.params:
            return  # real firmware ignores unknown names (the GCS times out)
        param = table.params[name]
        value = table.decode_set(param, msg.param_value)
        if value is not None:
            param.value = value
            self._apply_param(name)
        for link in self.links:  # the new value goes to every ground station
            for p in list(link.peers):
                self._send_param(p, table.index(name))

    def _send_param(self, peer: Peer, index: int) -> None:
        param = self.params.by_index(index)
        assert param is not None
        self.send(peer, mavlink.MAVLink_param_value_message(
            param.name.encode("ascii"), self.params.wire_value(param), param.type, len(self.params.order),
            index))

    def _apply_param(self, name: str) -> None:
        p = self.params
        if name in ("WPNAV_SPEED", "MPC_XY_CRUISE"):
            self.flight.perf.cruise = p[name] / (100.0 if name == "WPNAV_SPEED" else 1.0)
        elif name in ("WPNAV_SPEED_UP", "MPC_TKO_SPEED"):
            self.flight.perf.climb = p[name] / (100.0 if name == "WPNAV_SPEED_UP" else 1.0)
        elif name in ("LAND_SPEED", "MPC_LAND_SPEED"):
            self.flight.perf.descent = p[name] / (100.0 if name == "LAND_SPEED" else 1.0)
        elif name in ("FS_GCS_TIMEOUT", "COM_DL_LOSS_T"):
            self._failsafe_timer.duration_s = max(p[name], 0.1)

    def _rtl_params(self) -> tuple[float, float]:
        if self.flavour.name == "ardupilot":
            return self.params["RTL_ALT"] / 100.0, self.params["RTL_LOIT_TIME"] / 1000.0
        return self.params["RTL_RETURN_ALT"], self.params["RTL_LAND_DELAY"]

    def _acceptance_default(self) -> float:
        if self.flavour.name == "ardupilot":
            return self.params["WPNAV_RADIUS"] / 100.0
        return self.params["NAV_ACC_RAD"]

    # ================================================================== geometry
    def _en_of(self, lat: float, lon: float) -> tuple[float, float]:
        e, n = self.frame.to_en(lat, lon)
        return float(e), float(n)

    def _item_enu(self, item: MissionItem) -> Vec3:
        key = (item.x, item.y, item.frame, item.z)
        cached = self._enu_cache.get(key)
        if cached is None:
            e, n = self._en_of(item.x / 1e7, item.y / 1e7) if (item.x or item.y) else (0.0, 0.0)
            up = item.z - self.home[2] if item.frame in ABSOLUTE_FRAMES else item.z
            cached = (e, n, float(up))
            if len(self._enu_cache) > 100_000:
                self._enu_cache.clear()
            self._enu_cache[key] = cached
        return cached

    def home_item(self) -> MissionItem:
        return MissionItem(seq=0, frame=FRAME_GLOBAL, command=16, x=round(self.home[0] * 1e7),
                           y=round(self.home[1] * 1e7), z=float(np.float32(self.home[2])), autocontinue=1)

    def limit_check(self, item: MissionItem, mission_type: int) -> str | None:
        """Why the vehicle refuses this item (fence, altitude limit), or None."""
        if mission_type != MissionType.MISSION or not (item.x or item.y) or item.frame == 2:
            return None
        e, n, up = self._item_enu(item)
        if self.alt_limit_m is not None and up > self.alt_limit_m + 1e-6:
            return f"Mission item {item.seq} above altitude limit {self.alt_limit_m:g} m"
        why = fence.fence_refusal((e, n), self._zones, self.flavour.fence_inside_all)
        if why is not None:
            return f"Mission item {item.seq} {why}"
        return None

    def _rebuild_zones(self) -> None:
        uploaded = fence.zones_from_items(self.store.items(MissionType.FENCE),
                                          lambda it: self._item_enu(it)[:2])
        self._zones = self._fixed_zones + uploaded

    # ================================================================== mission host hooks
    def executing_seq(self) -> int | None:
        if self.runner.state == MISSION_STATE_NOT_STARTED and self.flavour.name == "px4":
            return self.runner.current
        return self.runner.executing if self.flavour.name == "ardupilot" else self.runner.current

    def mission_committed(self, mission_type: int, items: list[MissionItem], current: int | None,
                          changed: tuple[int, int] | None) -> None:
        if mission_type == MissionType.FENCE:
            self._rebuild_zones()
            return
        if mission_type != MissionType.MISSION:
            return
        now = self.clock.now()
        runner = self.runner
        was_running = runner.running
        runner.set_items(items)
        if self.flavour.name == "px4":
            # PX4 restarts the mission at the `current` of the new upload (or 0).
            start = current if current is not None and current < len(items) else 0
            if not items:
                runner.pause(now)
                runner.current = 0
                if was_running:
                    self._enter_mode(self.flavour.hold_mode, now)
                return
            runner.current = start
            if runner.state == MISSION_STATE_COMPLETE:
                runner.state = MISSION_STATE_NOT_STARTED
            if was_running:
                runner.start(now, start)
            else:
                self._on_current_changed(start)
        else:
            # ArduPilot flies the nav command it holds to completion, then reads the new list.
            if not was_running and runner.current >= len(items):
                runner.current = runner.first_seq
        self.store.current_seq = runner.current

    # ================================================================== runner events
    def _on_reached(self, seq: int) -> None:
        self.reached_log.append((seq, self.clock.now()))
        self.broadcast(mavlink.MAVLink_mission_item_reached_message(seq))
        if self.flavour.reached_repeats:
            self._reached_repeats = [[seq, self.flavour.reached_repeats]]
            self._next_reached_repeat = self.clock.now() + 1.0

    def _send_reached_repeats(self, now: float) -> None:
        if not self._reached_repeats or now < self._next_reached_repeat:
            return
        entry = self._reached_repeats[0]
        self.broadcast(mavlink.MAVLink_mission_item_reached_message(entry[0]))
        entry[1] -= 1
        if entry[1] <= 0:
            self._reached_repeats = []
            self._next_reached_repeat = math.inf
        else:
            self._next_reached_repeat = now + 1.0

    def _on_current_changed(self, seq: int) -> None:
        self.store.current_seq = seq
        snap = self.snapshot()
        self.broadcast(build(ID_MISSION_CURRENT, snap))

    def _on_mission_complete(self, t: float) -> None:
        if self.flavour.name == "ardupilot":
            self.statustext("Mission complete" if not self.flight.landed else "Mission complete, disarming")
            if self.flight.landed:
                self._disarm_now("Disarming motors")
            else:
                self.flight.stop(t, "hold")  # ArduCopter loiters in AUTO
        else:
            if self.flight.landed:
                self._start_disarm_timer(self.params["COM_DISARM_LAND"], 0.0)
            else:  # AUTO.LOITER at the last item's position
                self.mode = self.flavour.hold_mode
                self.flight.settle(t)
        self.broadcast(build(ID_MISSION_CURRENT, self.snapshot()))

    def _on_touchdown(self, t: float) -> None:
        if self.flavour.name == "ardupilot":
            self._disarm_now("Disarming motors")
        else:
            self._start_disarm_timer(self.params["COM_DISARM_LAND"], 0.0)

    def _start_disarm_timer(self, duration_s: float, floor_s: float) -> None:
        """Disarm after `duration_s` on the ground. Before a first takeoff the wall floor gives a
        ground station time to start the mission; after a landing nothing needs waiting for."""
        self._disarm_timer.duration_s = duration_s
        self._disarm_timer.floor_s = floor_s
        self._disarm_timer.start()

    # ================================================================== modes
    def _behaviour(self, mode: str | None = None) -> str:
        return self.flavour.mode_behaviour.get(mode or self.mode, BEHAVIOUR_HOLD)

    def set_mode_number(self, custom_mode: int) -> int:
        name = self.flavour.mode_name(int(custom_mode))
        if name is None:
            return MAV_RESULT_FAILED if self.flavour.name == "ardupilot" else MAV_RESULT_UNSUPPORTED
        return self.set_mode_name(name)

    def set_mode_name(self, name: str) -> int:
        now = self.clock.now()
        refusal = self._mode_refusal(name)
        if refusal is not None:
            self.statustext(refusal, SEV_WARNING)
            return MAV_RESULT_FAILED if self.flavour.name == "ardupilot" else MAV_RESULT_TEMPORARILY_REJECTED
        self._enter_mode(name, now)
        return MAV_RESULT_ACCEPTED

    def _mode_refusal(self, name: str) -> str | None:
        behaviour = self._behaviour(name)
        if behaviour == BEHAVIOUR_MISSION and not self.runner.has_mission:
            return "Mode change to AUTO failed: no mission" if self.flavour.name == "ardupilot" \
                else "Mode change to Mission rejected: no valid mission"
        if (self.flavour.name == "ardupilot" and behaviour == BEHAVIOUR_MISSION and self.armed
                and self.flight.landed and not self.runner.starts_with_takeoff()):
            return "Auto: Missing Takeoff Cmd"
        if behaviour in (BEHAVIOUR_RTL, BEHAVIOUR_LAND, BEHAVIOUR_TAKEOFF) and not self._ekf_ready():
            return "Mode change failed: need position estimate"
        return None

    def _enter_mode(self, name: str, now: float) -> None:
        previous = self._behaviour()
        self.mode = name
        behaviour = self._behaviour()
        if previous == BEHAVIOUR_MISSION and behaviour != BEHAVIOUR_MISSION:
            self.runner.pause(now)
        if behaviour == BEHAVIOUR_MISSION:
            self._maybe_start_mission(now)
        elif behaviour == BEHAVIOUR_RTL:
            if self.armed and not self.flight.landed:
                alt, loiter = self._rtl_params()
                self.flight.rtl(now, alt, loiter, self._on_touchdown)
        elif behaviour == BEHAVIOUR_LAND:
            if self.armed and not self.flight.landed:
                self.flight.land(now, self._on_touchdown)
        elif behaviour == BEHAVIOUR_TAKEOFF:
            if self.armed:
                self._takeoff_px4(now, self.params["MIS_TAKEOFF_ALT"])
        else:
            self.flight.stop(now, "hold")

    def _maybe_start_mission(self, now: float) -> None:
        """Fly the mission if allowed: armed, and for ArduCopter on the ground, auto-armed."""
        if not self.armed or self.runner.running:
            return
        if self.flavour.name == "ardupilot" and self.flight.landed and not self.auto_armed:
            return  # ArduCopter waits for MISSION_START (no throttle stick here)
        self.runner.start(now)

    def _update_auto_state(self, now: float) -> None:
        if self.armed and not self.flight.landed:
            self.auto_armed = True

    # ================================================================== commands
    def _ekf_ready(self) -> bool:
        return self.clock.now() >= self.prearm_s

    def arm(self, force: bool = False) -> int:
        if self.armed:
            return MAV_RESULT_ACCEPTED
        if not force:
            if not self._ekf_ready():
                self.statustext(self.flavour.arm_refused_text, SEV_CRITICAL)
                return self.flavour.arm_refused_result
            if self.mode not in self.flavour.armable_modes:
                self.statustext("Arm: Mode not armable" if self.flavour.name == "ardupilot"
                                else "Arming denied: not allowed in this mode", SEV_CRITICAL)
                return self.flavour.arm_refused_result
        now = self.clock.now()
        self.armed = True
        self.auto_armed = False
        self.flight.stop(now)
        self._start_disarm_timer(self.params["DISARM_DELAY"] if self.flavour.name == "ardupilot"
                                 else self.params["COM_DISARM_PRFLT"], self.timing.disarm_floor_s)
        self.statustext("Arming motors" if self.flavour.name == "ardupilot" else "Armed by external command")
        if self._behaviour() == BEHAVIOUR_MISSION and self.flavour.name == "px4":
            self._maybe_start_mission(now)
        return MAV_RESULT_ACCEPTED

    def disarm(self, force: bool = False) -> int:
        if not self.armed:
            return MAV_RESULT_ACCEPTED
        if not self.flight.landed and not force:
            self.statustext("Disarm: vehicle in air" if self.flavour.name == "ardupilot"
                            else "Disarming denied: not landed", SEV_CRITICAL)
            return MAV_RESULT_FAILED if self.flavour.name == "ardupilot" else MAV_RESULT_TEMPORARILY_REJECTED
        self._disarm_now("Disarming motors" if self.flavour.name == "ardupilot"
                         else "Disarmed by external command")
        return MAV_RESULT_ACCEPTED

    def _disarm_now(self, text: str) -> None:
        now = self.clock.now()
        if not self.armed:
            return
        self.armed = False
        self.auto_armed = False
        self._disarm_timer.stop()
        self.runner.pause(now)
        if not self.flight.landed:  # forced disarm in the air: it falls
            e, n, _ = self.flight.position(now)
            self.flight.leg = hold(now, (e, n, 0.0))
            self.flight.landed = True
        self.flight.stop(now)
        self.statustext(text)

    def _check_auto_disarm(self, now: float) -> None:
        if not self.armed or not self.flight.landed or self.flight.activity == "takeoff":
            self._disarm_timer.stop()
            return
        if self._disarm_timer.expired():
            self._disarm_now("Disarming motors" if self.flavour.name == "ardupilot"
                             else "Disarmed by auto preflight disarming")

    def takeoff_command(self, alt: float) -> int:
        now = self.clock.now()
        if not self.armed:
            self.statustext("Takeoff: vehicle not armed" if self.flavour.name == "ardupilot"
                            else "Takeoff denied: disarmed", SEV_WARNING)
            return MAV_RESULT_FAILED if self.flavour.name == "ardupilot" else MAV_RESULT_TEMPORARILY_REJECTED
        if self.flavour.name == "ardupilot":
            if self.mode != "GUIDED" or not self.flight.landed:
                return MAV_RESULT_FAILED
            self.auto_armed = True
            self.flight.takeoff(now, max(alt, 1.0), lambda t: self.flight.stop(t, "hold"))
            return MAV_RESULT_ACCEPTED
        # PX4: param7 is AMSL; NaN means MIS_TAKEOFF_ALT above home
        rel = self.params["MIS_TAKEOFF_ALT"] if not math.isfinite(alt) else alt - self.home[2]
        self.mode = self.flavour.takeoff_mode or self.mode
        self.runner.pause(now)
        self._takeoff_px4(now, rel)
        return MAV_RESULT_ACCEPTED

    def _takeoff_px4(self, now: float, rel_alt: float) -> None:
        def done(t: float) -> None:
            self._enter_mode(self.flavour.hold_mode, t)
        self.flight.takeoff(now, max(rel_alt, 1.0), done)

    def mission_start(self, first: int) -> int:
        now = self.clock.now()
        if not self.runner.has_mission:
            return MAV_RESULT_FAILED if self.flavour.name == "ardupilot" else MAV_RESULT_DENIED
        if not self.armed and self.flavour.name == "ardupilot":
            return MAV_RESULT_FAILED
        if self.flavour.name == "ardupilot":
            if self._behaviour() != BEHAVIOUR_MISSION:
                refusal = self._mode_refusal(self.flavour.mission_mode)
                if refusal is not None:
                    self.statustext(refusal, SEV_WARNING)
                    return MAV_RESULT_FAILED
                self.mode = self.flavour.mission_mode
            self.auto_armed = True
            if not self.runner.running:
                self.runner.start(now, first if first > 0 else None)
            return MAV_RESULT_ACCEPTED
        if first > 0:
            self.runner.current = first
        self._enter_mode(self.flavour.mission_mode, now)
        return MAV_RESULT_ACCEPTED

    def set_mission_current(self, seq: int) -> int:
        now = self.clock.now()
        count = len(self.runner.items)
        if not (self.runner.first_seq <= seq < count or (seq == 0 and count > self.runner.first_seq)):
            self.statustext("WPM: WP CURR CMD: Not in list" if self.flavour.name == "px4"
                            else "Mission item out of range", SEV_WARNING)
            return MAV_RESULT_DENIED if self.flavour.name == "px4" else MAV_RESULT_FAILED
        seq = max(seq, self.runner.first_seq)
        if self.protocol.upload is not None and self.flavour.name == "px4":
            self.statustext("WPM: IGN WP CURR CMD: Busy", SEV_CRITICAL)
            return MAV_RESULT_TEMPORARILY_REJECTED
        self.runner.set_current(now, seq)
        if self._behaviour() == BEHAVIOUR_MISSION and not self.runner.running:
            self._maybe_start_mission(now)
        return MAV_RESULT_ACCEPTED

    def reposition(self, lat: float, lon: float, alt: float, speed: float) -> int:
        now = self.clock.now()
        if not self.armed or self.flight.landed or not (math.isfinite(lat) and math.isfinite(lon)):
            return MAV_RESULT_FAILED if self.flavour.name == "ardupilot" else MAV_RESULT_DENIED
        if self.flavour.name == "ardupilot" and self.mode != "GUIDED":
            return MAV_RESULT_FAILED
        if self.flavour.name == "px4":
            self._enter_mode(self.flavour.hold_mode, now)
        e, n = self._en_of(lat, lon)
        up = alt - self.home[2] if math.isfinite(alt) else self.flight.position(now)[2]
        if speed > 0:
            self.flight.perf.cruise = speed
        self.flight.goto(now, (e, n, up), self._acceptance_default(), 0.0,
                         lambda t: self.flight.stop(t, "hold"))
        return MAV_RESULT_ACCEPTED

    def _on_position_target(self, msg: mavlink.MAVLink_message) -> None:
        flying_guided = self.mode == "GUIDED" and self.armed and not self.flight.landed
        if self.flavour.name == "ardupilot" and flying_guided:
            now = self.clock.now()
            e, n = self._en_of(msg.lat_int / 1e7, msg.lon_int / 1e7)
            self.flight.goto(now, (e, n, float(msg.alt)), self._acceptance_default(), 0.0,
                             lambda t: self.flight.stop(t, "hold"))

    # ================================================================== failsafe
    def _check_failsafe(self, now: float) -> None:
        if self.in_failsafe and self._failsafe_action_timer.expired():
            self._failsafe_action_timer.stop()
            self.statustext("Failsafe: returning to launch", SEV_CRITICAL)
            self._enter_mode(self.flavour.rtl_mode, now)
            return
        if (not self.gcs_failsafe or not self._gcs_seen or self.in_failsafe or not self.armed
                or self.flight.landed or not self._failsafe_timer.expired()):
            return
        self.in_failsafe = True
        if self.flavour.name == "ardupilot":
            self.statustext("GCS Failsafe", SEV_CRITICAL)
            self._enter_mode(self.flavour.rtl_mode, now)
        else:
            self.statustext("Connection to ground station lost", SEV_CRITICAL)
            self._enter_mode(self.flavour.hold_mode, now)
            self._failsafe_action_timer.duration_s = self.params["COM_FAIL_ACT_T"]
            self._failsafe_action_timer.start()
