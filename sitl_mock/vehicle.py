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

from sitl_mock import commands, signing
from sitl_mock import fence as geofence
from sitl_mock.battery import Battery, Pack, battery_params
from sitl_mock.behaviour import AutopilotBehaviour, PowerCut
from sitl_mock.clock import SimClock, Timer
from sitl_mock.firmware import Firmware
from sitl_mock.flavour import FLAVOURS
from sitl_mock.flight import Flight
from sitl_mock.kinematics import Vec3
from sitl_mock.mission_protocol import SEV_INFO, SEV_WARNING, VehicleMissionProtocol
from sitl_mock.mission_runner import (
    MissionRunner,
    RunnerEvents,
)
from sitl_mock.mission_store import MissionStore
from sitl_mock.param_server import ParamServer
from sitl_mock.params import ParamTable
from sitl_mock.readiness import Readiness, arducopter_timeline, flat_timeline
from sitl_mock.telemetry import (
    StreamTable,
)
from sitl_mock.telemetry_out import TelemetryOut
from sitl_mock.transport import Endpoint, MockLink, Peer, open_link, parse_connection
from uavmon.errors import BadInput
from uavmon.geo.frame import DEFAULT_ORIGIN, LocalFrame
from uavmon.mavlink.signing import SigningKey, parse_key_hex
from uavmon.mavlink.wire import mavlink
from uavmon.mission.items import MissionItem, MissionType

DEFAULT_HOME: tuple[float, float, float] = (DEFAULT_ORIGIN[0], DEFAULT_ORIGIN[1], 1800.0)
MAV_TYPE_GCS = 6
COMPID_AUTOPILOT = 1
LOOP_MAX_SLEEP_S = 0.05
LOOP_MIN_SLEEP_S = 0.001
REJECT_TEXT_INTERVAL_S = 1.0
DESCENT_FAST_MPS = 1.5  # a landing above 10 m: ArduCopter WPNAV_SPEED_DN, PX4 MPC_Z_V_AUTO_DN

@dataclass(frozen=True)
class Timing:
    """Wall-clock floors for timers that wait on a ground station (see `sitl_mock.clock`)."""

    rerequest_floor_s: float = 0.2
    transfer_timeout_floor_s: float = 3.0
    failsafe_floor_s: float = 3.0
    disarm_floor_s: float = 10.0
    max_stream_hz: float = 100.0
    max_heartbeat_hz: float = 50.0


class MockVehicle(AutopilotBehaviour, TelemetryOut, ParamServer):
    """A simulated ArduCopter or PX4 multicopter, or ArduPlane fixed wing (`autopilot`, one of
    `sitl_mock.flavour.FLAVOURS`), that ground stations fly over MAVLink."""

    def __init__(self, links: Sequence[str] = ("udpin:127.0.0.1:0",), autopilot: str = "px4",
                 speedup: float = 1.0, home: tuple[float, float, float] = DEFAULT_HOME, sysid: int = 1,
                 signing_key: SigningKey | bytes | str | None = None,
                 fence: Sequence[tuple[float, float]] | None = None,
                 alt_limit_m: float | None = None, mission_store: str | None = None,
                 truncating_upload: bool = False, gcs_failsafe: bool = True,
                 prearm_s: float | None = None, timing: Timing = Timing(),
                 on_text: Callable[[str], None] | None = None, boot_s: float | None = None,
                 boot_on_connect: bool = False, battery: Pack | None = None,
                 power_cut_after_write: int | None = None) -> None:
        if autopilot not in FLAVOURS:
            raise BadInput(f"--autopilot: expected one of {', '.join(FLAVOURS)}, got {autopilot!r}")
        if not 1 <= sysid <= 255:
            raise BadInput(f"--sysid: expected 1..255, got {sysid}")
        if not (speedup > 0 and math.isfinite(speedup)):
            raise BadInput(f"--speedup: expected a positive number, got {speedup}")
        if isinstance(signing_key, str):
            signing_key = parse_key_hex(signing_key)
        if isinstance(signing_key, SigningKey):
            signing_key = signing_key.secret
        if signing_key is not None and len(signing_key) != 32:
            raise BadInput("--signing-key: a signing key is 32 bytes")
        if fence is not None and len(fence) < 3:
            raise BadInput(f"--fence: an inclusion polygon needs at least 3 vertices, got {len(fence)}")
        if not links:
            raise BadInput("--link: at least one link is needed")
        if power_cut_after_write is not None and power_cut_after_write < 1:
            raise BadInput(f"--power-cut-after-write: expected a number >= 1, got {power_cut_after_write}")
        self.flavour: Firmware = FLAVOURS[autopilot]
        self.sysid = sysid
        self.home = home
        self.frame = LocalFrame(home[0], home[1])
        self.clock = SimClock(speedup)
        # SITL does not boot until a ground station connects to its first TCP port: its
        # clock, and so the boot's stages, start then (a GCS's first command lands early).
        self.boot_on_connect = boot_on_connect
        self.clock.held = boot_on_connect
        self.timing = timing
        self.alt_limit_m = alt_limit_m
        self.gcs_failsafe = gcs_failsafe
        self.prearm_s = self.flavour.prearm_s if prearm_s is None else prearm_s
        if boot_s is not None and not (math.isfinite(boot_s) and boot_s >= 0):
            raise BadInput(f"--boot-s: expected a number of seconds >= 0, got {boot_s}")
        if not (math.isfinite(self.prearm_s) and self.prearm_s >= 0):
            raise BadInput(f"--ready-s: expected a number of seconds >= 0, got {self.prearm_s}")
        self.readiness = Readiness(arducopter_timeline(self.prearm_s, boot_s) if self.flavour.staged_boot
                                   else flat_timeline(self.prearm_s))
        self._boot_checked_t = -math.inf  # stages up to here have been announced
        self._reached_pending: tuple[int, float] | None = None  # ArduCopter sends the latest only
        self._written_while_flying: int | None = None  # ArduCopter: the nav item a write found
        self._prearm_shown_t = 0.0  # ArduCopter's periodic "PreArm: ..." report
        self._prearm_passed = False
        self._prearm_report_now = False
        self.on_text = on_text
        self._key = signing_key
        self._lock = threading.RLock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._loop_error: BaseException | None = None
        # a fault for tests of a ground station's recovery: power lost right after the N-th
        # stored mission write, before its ACK (`powered_off` then; the links are closed)
        self.power_cut_after_write = power_cut_after_write
        self.writes_stored = 0
        self.powered_off = False

        self.params = ParamTable(self.flavour, sysid, battery_params(self.flavour.battery_family, battery))
        self.flight: Flight = self.flavour.make_flight(home[2])
        self.battery = Battery(self.flavour.battery_family, battery, self.params)  # None: it never drains
        self.flight.on_leg_end = self.battery.on_leg
        self.mode = self.flavour.boot_mode
        self.armed = False
        self.auto_armed = False  # ArduCopter: the mission may leave the ground
        self.in_failsafe = False
        self._gcs_seen = False
        self._fixed_zones = ([geofence.Zone(True, polygon=tuple(self._en_of(*p) for p in fence))]
                             if fence else [])
        self._zones: list[geofence.Zone] = list(self._fixed_zones)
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
        self.protocol: VehicleMissionProtocol = self.flavour.mission_protocol(
            self, self.store, truncating_upload=truncating_upload,
            rerequest_floor_s=timing.rerequest_floor_s, timeout_floor_s=timing.transfer_timeout_floor_s)
        self.runner = MissionRunner(self.flight, self.flavour, self._item_enu, RunnerEvents(
            reached=self._on_reached, current_changed=self._on_current_changed,
            completed=self._on_mission_complete, touched_down=self._on_touchdown,
            rtl_params=self._rtl_params, started=self._on_item_started))
        self.runner.set_items(self.store.items(MissionType.MISSION))
        self._rebuild_zones()
        # PX4 resumes at the current item it stored; ArduPilot restarts at item 1 after a boot.
        stored_current = self.store.current_seq
        if self.flavour.resumes_stored_current and 0 < stored_current < len(self.runner.items):
            self.runner.current = stored_current

        endpoints = [parse_connection(text) for text in links]
        self.links: list[MockLink] = []
        self.streams: dict[int, StreamTable] = {}
        try:
            for endpoint in endpoints:
                self._open(endpoint)
        except BaseException:
            self._close_links()
            raise

    def _open(self, endpoint: Endpoint, max_stream_hz: float | None = None) -> MockLink:
        index = len(self.links)
        link = open_link(endpoint, index, self._codec_factory(index))
        cap = self.timing.max_stream_hz if max_stream_hz is None else max_stream_hz
        table = StreamTable(cap, self.timing.max_heartbeat_hz)
        for msg_id, hz in self.flavour.streams_at_boot.items():
            table.set_rate(msg_id, hz, self.clock.now())
        self.streams[index] = table
        self.links.append(link)
        return link

    def add_link(self, connection: str, max_stream_hz: float | None = None) -> str:
        """Serve one more link while running (a second radio, a GCS that reconnects elsewhere).

        `max_stream_hz` caps this link's streams instead of `Timing.max_stream_hz` (a link that
        needs dense positions at a high speedup, such as the simulated cluster heads')."""
        endpoint = parse_connection(connection)
        if max_stream_hz is not None and not (math.isfinite(max_stream_hz) and max_stream_hz > 0):
            raise BadInput(f"max_stream_hz: expected a positive number, got {max_stream_hz}")
        with self._lock:
            return self._open(endpoint, max_stream_hz).describe()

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
            if self.boot_on_connect:
                self._wait_for_first_gcs()
            while not self._stop.is_set():
                self._wait_for_io()
                with self._lock:
                    self._tick()
        except PowerCut:
            self.powered_off = True
            self._close_links()  # as the kernel closes a dead process's sockets
        except BaseException as exc:
            self._loop_error = exc
            raise

    def _wait_for_first_gcs(self) -> None:
        """Until someone is connected on the first link; then the clock starts from 0."""
        first = self.links[0]
        while not self._stop.is_set() and not first.peers:
            self._wait_for_io()
        with self._lock:
            self.clock.rebase()

    @property
    def loop_error(self) -> BaseException | None:
        return self._loop_error

    def _wait_for_io(self) -> None:
        readers: list = []
        writers: list = []
        owner: dict[int, MockLink] = {}
        for link in self.links:
            for sock in link.read_sockets():
                readers.append(sock)
                owner[sock.fileno()] = link
            for sock in link.write_sockets():
                writers.append(sock)
                owner[sock.fileno()] = link
        # Wake for the next due event, but at most once a millisecond: what falls due within
        # one millisecond goes out together (input still wakes the loop at once).
        timeout = min(max(self._next_wakeup() - self.clock.wall(), LOOP_MIN_SLEEP_S), LOOP_MAX_SLEEP_S)
        try:
            readable, writable, _ = select.select(readers, writers, [], timeout)
        except (OSError, ValueError):
            return  # a socket closed under us; the next round rebuilds the lists
        now = self.clock.wall()
        for sock in writable:
            link = owner.get(sock.fileno())
            if link is not None:
                with self._lock:  # a send from another thread (statustext) grows the same backlog
                    link.on_writable(sock)
        for sock in readable:
            link = owner.get(sock.fileno())
            if link is None:
                continue
            for peer, data in link.on_readable(sock, now):
                with self._lock:
                    self._receive(peer, data)
        with self._lock:
            for link in self.links:
                link.flush()  # answers go out before the next wait

    def _next_wakeup(self) -> float:
        due = [self.clock.wall_of(self.flight.next_event_t), self.protocol.next_wall_due(),
               self._failsafe_timer.wall_due(), self._failsafe_action_timer.wall_due(),
               self._disarm_timer.wall_due(), self.clock.wall_of(self._next_reached_repeat),
               self.clock.wall_of(self.readiness.next_stage_after(self._boot_checked_t))]
        due.extend(self.clock.wall_of(table.earliest_due()) for table in self.streams.values())
        return min(due)

    def _tick(self) -> None:
        now = self.clock.now()
        self._advance_boot(now)
        self._send_streams(now)  # advances the flight through each telemetry instant in order
        self.flight.advance(now)
        self._check_battery(now)
        self._check_mission_change(now)
        self._update_auto_state(now)
        self.protocol.update()
        self._check_failsafe(now)
        self._check_auto_disarm(now)
        self._report_prearm(now)
        self._send_reached_repeats(now)
        self._flush_reached()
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
        """Drop it, and tell that sender why: at most once a second per sender and message type,
        so a refused mission upload is explained even just after the refusal of something else
        (connect's own requests), however quickly the upload gives up."""
        self.counters["rejected_unsigned"] += 1
        wall = self.clock.wall()
        sender = (peer.link.index, peer.address, msg.get_srcSystem(), msg.get_msgId())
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
            self.statustext(self.flavour.failsafe_cleared_text, SEV_INFO)

    # ================================================================== sending
    def send(self, peer: Peer, msg: mavlink.MAVLink_message) -> None:
        try:
            data = msg.pack(peer.codec)
        except Exception:
            self.counters["bad_frames"] += 1
            return
        peer.codec.seq = (peer.codec.seq + 1) % 256
        peer.link.send(peer, data)

    def broadcast(self, msg: mavlink.MAVLink_message, links: Iterable[MockLink] | None = None) -> None:
        with self._lock:  # also called from other threads (tests, a CLI's own messages)
            for link in (self.links if links is None else links):
                for peer in list(link.peers):
                    self.send(peer, msg)

    def statustext(self, text: str, severity: int = SEV_INFO) -> None:
        if self.on_text is not None:
            self.on_text(text)
        self.broadcast(mavlink.MAVLink_statustext_message(severity, text.encode("ascii", "replace")[:50]))
