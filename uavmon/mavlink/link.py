"""One MAVLink link to one vehicle: the connection, its reader thread, our heartbeat.

Why a single reader: pymavlink connections are not safe to read from two threads, and a
mission transfer, a command and the telemetry all want the same messages. So exactly one
thread calls `recv_msg`; every message it gets is handed to *listeners* (callbacks run in
the reader thread, which must be quick: telemetry) and to *subscriptions* (a queue per
waiter: a mission transfer or a command waiting for its ACK). All access to the pymavlink
object (parsing, packing, signing counters) happens under one lock, so sends from any
thread are safe.

A second thread sends our GCS HEARTBEAT (1 Hz of vehicle time, at least 1 Hz and at most
10 Hz of wall time, so a sped-up vehicle still sees its ground station often enough),
flushes the tlog, and watches the vehicle's heartbeat: losing it for `heartbeat_timeout_s`
(on the `deadline` rule) marks the vehicle lost and calls the `on_lost` callbacks; the next
heartbeat calls `on_regained`. A vehicle that rebooted faster than that (its clock started
again) is announced the same way: `on_lost`, then `on_regained(rebooted=True)`.

The vehicle is the first *autopilot* that sends a HEARTBEAT (autopilot not INVALID, type
not GCS/gimbal/ADS-B/onboard controller), optionally with a given system id; other ground
stations and components on the same link are ignored.
"""

from __future__ import annotations

import contextlib
import logging
import queue
import threading
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass

from uavmon.mavlink.connstr import ConnectionSpec, parse_connection
from uavmon.mavlink.deadline import Deadline, VehicleClock, wall_now
from uavmon.mavlink.errors import LinkTimeout
from uavmon.mavlink.link_quality import LossMeter
from uavmon.mavlink.opener import open_connection
from uavmon.mavlink.resend_timer import ResendTimer
from uavmon.mavlink.signing import SigningKey, setup_signing, signing_rejections
from uavmon.mavlink.tlog import TlogWriter
from uavmon.mavlink.wire import mavlink

log = logging.getLogger("uavmon.mavlink")

GCS_SYSID = 255
GCS_COMPID = mavlink.MAV_COMP_ID_MISSIONPLANNER  # 190
HEARTBEAT_TIMEOUT_S = 3.0
HEARTBEAT_LOSS_WALL_FLOOR_S = 1.5  # a vehicle's heartbeats may come at 1 Hz wall whatever its speedup
REGAIN_TIME_WAIT_S = 1.0  # how long to wait for a time_boot_ms to tell a reboot after a loss
_NOT_VEHICLES = frozenset({mavlink.MAV_TYPE_GCS, mavlink.MAV_TYPE_GIMBAL, mavlink.MAV_TYPE_ADSB,
                           mavlink.MAV_TYPE_ONBOARD_CONTROLLER, mavlink.MAV_TYPE_CAMERA})

Message = object  # a pymavlink MAVLink_message
Listener = Callable[[Message], None]


@dataclass(frozen=True)
class VehicleIdentity:
    """Who we are talking to, from its first HEARTBEAT."""

    sysid: int
    compid: int
    autopilot: int  # MAV_AUTOPILOT: 3 ArduPilot, 12 PX4, 0 generic (e.g. MAVSDK server)
    mav_type: int  # MAV_TYPE


def is_vehicle_heartbeat(msg) -> bool:
    """A HEARTBEAT from an autopilot (not from a GCS, a gimbal or a camera)."""
    return (msg.autopilot != mavlink.MAV_AUTOPILOT_INVALID and msg.type not in _NOT_VEHICLES
            and msg.get_srcComponent() != mavlink.MAV_COMP_ID_GIMBAL)


class Subscription:
    """A queue of the messages of some types that pass a predicate, from subscribe() on."""

    def __init__(self, link: Link, types: frozenset[str], predicate: Callable[[Message], bool] | None):
        self._link = link
        self.types = types
        self._predicate = predicate
        self._queue: queue.SimpleQueue = queue.SimpleQueue()

    def offer(self, msg) -> None:
        if self._predicate is None or self._predicate(msg):
            self._queue.put(msg)

    def get(self, timeout_s: float):
        """The next message, or None after `timeout_s` seconds of wall time."""
        try:
            return self._queue.get(timeout=max(0.0, timeout_s))
        except queue.Empty:
            return None

    def close(self) -> None:
        self._link._remove_subscription(self)

    def __enter__(self) -> Subscription:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


@dataclass
class LinkStats:
    received: int = 0
    sent: int = 0
    bad_data: int = 0
    listener_errors: int = 0
    reader_errors: int = 0


class Link:
    """A pymavlink connection with one reader thread; see the module docstring.

    Use `Link.open(conn)` (or the `Vehicle` built on it); close with `close()` or `with`.
    """

    def __init__(self, spec: ConnectionSpec, *, source_system: int = GCS_SYSID,
                 source_component: int = GCS_COMPID, target_system: int | None = None,
                 tlog: str | None = None, signing_key: SigningKey | None = None,
                 heartbeat_timeout_s: float = HEARTBEAT_TIMEOUT_S) -> None:
        self.spec = spec
        self.source_system = source_system
        self.source_component = source_component
        self.wanted_sysid = target_system
        self.heartbeat_timeout_s = heartbeat_timeout_s
        self.clock = VehicleClock()
        self.stats = LinkStats()
        self.downlink = LossMeter()  # the vehicle's frames lost on the way to us
        self.resend_timer = ResendTimer()  # reply timeouts from the round trips measured here
        self.vehicle: VehicleIdentity | None = None
        self.vehicle_connected = False
        self.last_heartbeat = None
        self._vehicle_seen = threading.Event()
        self._io = threading.RLock()
        self._subs_lock = threading.Lock()
        self._subs: list[Subscription] = []
        self._listeners: list[tuple[frozenset[str] | None, Listener]] = []
        self._lost_callbacks: list[Callable[[], None]] = []
        self._regained_callbacks: list[Callable[[bool], None]] = []
        self._periodic: list[Callable[[], None]] = []
        self._stop = threading.Event()
        self._hb_deadline: Deadline | None = None
        self._reboots_at_loss = 0
        self._regained_at: float | None = None  # set by the reader, cleared by either thread
        self._regained_lock = threading.Lock()
        self._tlog = TlogWriter(tlog) if tlog else None
        try:
            self.conn = self._connect(spec)
        except BaseException:
            if self._tlog is not None:
                self._tlog.close()
            raise
        if signing_key is not None:
            setup_signing(self.conn, signing_key)
        self.conn.mav.set_send_callback(self._on_sent)
        self._reader = threading.Thread(target=self._read_loop, name="mavlink-reader", daemon=True)
        self._beater = threading.Thread(target=self._heartbeat_loop, name="mavlink-heartbeat",
                                        daemon=True)
        self._reader.start()
        self._beater.start()

    @classmethod
    def open(cls, connection: str | ConnectionSpec, **options) -> Link:
        spec = connection if isinstance(connection, ConnectionSpec) else parse_connection(connection)
        return cls(spec, **options)

    def _connect(self, spec: ConnectionSpec):
        return open_connection(spec, self.source_system, self.source_component)

    # ---- addresses and identity -------------------------------------------------------

    @property
    def local_address(self) -> tuple[str, int] | None:
        """The bound (host, port) of a UDP link (useful with port 0)."""
        port = getattr(self.conn, "port", None)
        if port is None or not hasattr(port, "getsockname"):
            return None
        return port.getsockname()[:2]

    def signing_rejections(self) -> tuple[int, int]:
        """(unsigned, wrongly signed) frames dropped because of signing."""
        with self._io:
            return signing_rejections(self.conn)

    def from_vehicle(self, msg) -> bool:
        v = self.vehicle
        return v is not None and msg.get_srcSystem() == v.sysid and msg.get_srcComponent() == v.compid

    def addressed_to_us(self, msg) -> bool:
        """True unless the message names another system/component as its target."""
        ts = getattr(msg, "target_system", 0)
        tc = getattr(msg, "target_component", 0)
        return ts in (0, self.source_system) and tc in (0, self.source_component)

    def wait_vehicle(self, timeout_s: float) -> VehicleIdentity:
        """Block until a vehicle heartbeat arrived; `LinkTimeout` after `timeout_s` (wall)."""
        if not self._vehicle_seen.wait(timeout_s):
            who = f"system {self.wanted_sysid}" if self.wanted_sysid is not None else "a vehicle"
            hint = ""
            unsigned, wrong = self.signing_rejections()
            if wrong:
                hint = f"; {wrong} messages had a wrong signature (is the key the vehicle's?)"
            elif unsigned:
                hint = (f"; {unsigned} unsigned messages were dropped "
                        "(is signing set up on the vehicle?)")
            elif self.stats.received:
                hint = f"; {self.stats.received} messages came, none a vehicle HEARTBEAT"
            raise LinkTimeout(f"no heartbeat from {who} on {self.spec.text} within "
                              f"{timeout_s:g} s{hint}")
        assert self.vehicle is not None
        return self.vehicle

    # ---- sending ----------------------------------------------------------------------

    @property
    def mav(self):
        """The pymavlink MAVLink object, for its *_encode methods (send with `send`)."""
        return self.conn.mav

    def send(self, msg) -> None:
        """Send one message (built with `link.mav.xxx_encode(...)`); safe from any thread."""
        with self._io:
            self.conn.mav.send(msg)

    def _on_sent(self, msg) -> None:
        self.stats.sent += 1
        if self._tlog is not None:
            self._tlog.record(bytes(msg.get_msgbuf()))

    def send_heartbeat(self) -> None:
        self.send(self.mav.heartbeat_encode(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID,
                                            0, 0, mavlink.MAV_STATE_ACTIVE))

    # ---- receiving --------------------------------------------------------------------

    def subscribe(self, types: Iterable[str], predicate: Callable[[Message], bool] | None = None,
                  ) -> Subscription:
        """Queue every later message of these types that passes `predicate`."""
        sub = Subscription(self, frozenset(types), predicate)
        with self._subs_lock:
            self._subs = [*self._subs, sub]
        return sub

    def _remove_subscription(self, sub: Subscription) -> None:
        with self._subs_lock:
            self._subs = [s for s in self._subs if s is not sub]

    def add_listener(self, callback: Listener, types: Iterable[str] | None = None) -> None:
        """Call `callback(msg)` in the reader thread for every message (of these types)."""
        self._listeners = [*self._listeners, (None if types is None else frozenset(types), callback)]

    def remove_listener(self, callback: Listener) -> None:
        self._listeners = [(t, c) for t, c in self._listeners if c is not callback]

    def on_lost(self, callback: Callable[[], None]) -> None:
        self._lost_callbacks.append(callback)

    def on_regained(self, callback: Callable[[bool], None]) -> None:
        """`callback(rebooted)` when heartbeats come back after a loss."""
        self._regained_callbacks.append(callback)

    def remove_callbacks(self, *callbacks: Callable) -> None:
        """Forget these `on_lost` / `on_regained` callbacks."""
        self._lost_callbacks = [c for c in self._lost_callbacks if c not in callbacks]
        self._regained_callbacks = [c for c in self._regained_callbacks if c not in callbacks]

    def add_periodic(self, callback: Callable[[], None]) -> None:
        """Call `callback()` about every 0.1 s from the heartbeat thread (keep it quick)."""
        self._periodic.append(callback)

    def _read_loop(self) -> None:
        conn = self.conn
        while not self._stop.is_set():
            try:
                with self._io:
                    msg = conn.recv_msg()
                if msg is None:
                    conn.select(0.05)
                    continue
                self._dispatch(msg)
            except Exception as exc:  # a broken socket must not kill the reader
                self.stats.reader_errors += 1
                log.debug("reader: %s", exc)
                if self._stop.is_set():
                    return
                time.sleep(0.05)

    def _dispatch(self, msg) -> None:
        mtype = msg.get_type()
        if mtype == "BAD_DATA":
            self.stats.bad_data += 1
            return
        self.stats.received += 1
        if self._tlog is not None:
            self._tlog.record(bytes(msg.get_msgbuf()))
        if mtype == "HEARTBEAT":
            self._on_heartbeat(msg)
        if self.from_vehicle(msg):
            self.downlink.update(msg.get_seq())
            boot_ms = getattr(msg, "time_boot_ms", None)
            if boot_ms is not None:
                reboots = self.clock.reboots
                self.clock.update(int(boot_ms))
                if self._regained_at is not None:
                    self._announce_regained()
                elif self.clock.reboots != reboots and self.vehicle_connected:
                    self._announce_reboot()
        for types, callback in self._listeners:
            if types is None or mtype in types:
                try:
                    callback(msg)
                except Exception as exc:
                    self.stats.listener_errors += 1
                    log.warning("listener %r failed on %s: %s", callback, mtype, exc)
        for sub in self._subs:
            if mtype in sub.types:
                sub.offer(msg)

    def _on_heartbeat(self, msg) -> None:
        if self.vehicle is None:
            if not is_vehicle_heartbeat(msg):
                return
            if self.wanted_sysid is not None and msg.get_srcSystem() != self.wanted_sysid:
                return
            self.vehicle = VehicleIdentity(msg.get_srcSystem(), msg.get_srcComponent(),
                                           msg.autopilot, msg.type)
            self.conn.target_system = self.vehicle.sysid
            self.conn.target_component = self.vehicle.compid
        if not self.from_vehicle(msg):
            return
        self.last_heartbeat = msg
        if not self.vehicle_connected and self._vehicle_seen.is_set():
            # Back after a loss. Whether it rebooted shows in its next time_boot_ms, which a
            # HEARTBEAT does not carry (and a rebooted ArduPilot streams nothing until asked):
            # ask for SYSTEM_TIME, and tell the callbacks once it came (or soon anyway).
            self._regained_at = wall_now()
            self.send(self.mav.command_long_encode(
                self.vehicle.sysid, self.vehicle.compid, mavlink.MAV_CMD_REQUEST_MESSAGE, 0,
                float(mavlink.MAVLINK_MSG_ID_SYSTEM_TIME), 0, 0, 0, 0, 0, 0))
        self._hb_deadline = Deadline(self.heartbeat_timeout_s, self.clock,
                                     wall_floor_s=HEARTBEAT_LOSS_WALL_FLOOR_S)
        self.vehicle_connected = True
        self._vehicle_seen.set()

    def _announce_reboot(self) -> None:
        """The vehicle rebooted faster than its heartbeat could be missed (its clock started
        again): for everyone listening, it was lost and is back, rebooted."""
        log.warning("the vehicle rebooted (its time_boot_ms started again)")
        self._reboots_at_loss = self.clock.reboots
        self.downlink.restart()
        for callback in self._lost_callbacks:
            self._safely(callback)
        for callback in self._regained_callbacks:
            self._safely(callback, True)

    def _announce_regained(self) -> None:
        """Tell the `on_regained` callbacks, once per regain: the reader (a time_boot_ms came)
        and the heartbeat thread (none came in time) may both try."""
        with self._regained_lock:
            if self._regained_at is None:
                return
            self._regained_at = None
        rebooted = self.clock.reboots != self._reboots_at_loss
        for callback in self._regained_callbacks:
            self._safely(callback, rebooted)

    def _heartbeat_loop(self) -> None:
        last_wall = -1e9
        last_vehicle = self.clock.now_s()
        while not self._stop.wait(0.1):
            now = wall_now()
            vehicle_now = self.clock.now_s()
            wall_gap = now - last_wall
            if wall_gap >= 1.0 or (vehicle_now - last_vehicle >= 1.0 and wall_gap >= 0.1):
                with contextlib.suppress(Exception):
                    self.send_heartbeat()
                last_wall, last_vehicle = now, vehicle_now
            deadline = self._hb_deadline
            if self.vehicle_connected and deadline is not None and deadline.expired():
                self.vehicle_connected = False
                self._reboots_at_loss = self.clock.reboots
                self.clock.mark_loss()
                self.downlink.restart()
                log.warning("vehicle heartbeat lost for %s", deadline.describe())
                for callback in self._lost_callbacks:
                    self._safely(callback)
            regained_at = self._regained_at  # once: the reader thread may clear it meanwhile
            if regained_at is not None and now - regained_at > REGAIN_TIME_WAIT_S:
                self._announce_regained()  # a vehicle that sends no time_boot_ms at all
            for callback in self._periodic:
                self._safely(callback)
            if self._tlog is not None:
                self._tlog.flush()

    def _safely(self, callback, *args) -> None:
        try:
            callback(*args)
        except Exception as exc:
            self.stats.listener_errors += 1
            log.warning("callback %r failed: %s", callback, exc)

    # ---- lifetime ---------------------------------------------------------------------

    def close(self) -> None:
        """Stop both threads, close the connection and the tlog. Idempotent."""
        if self._stop.is_set():
            return
        self._stop.set()
        for thread in (self._beater, self._reader):
            if thread is not threading.current_thread():
                thread.join(timeout=2.0)
        with contextlib.suppress(Exception):
            self.conn.close()
        if self._tlog is not None:
            self._tlog.close()

    def __enter__(self) -> Link:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
