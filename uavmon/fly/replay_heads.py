"""Replayed cluster heads: the sensor network's side of the closed loop, for any MAVLink vehicle.

Each cell's head buffers the events of a trace (the same events table `uavmon simulate`
builds: same grid, same rules) on the world clock, which is the vehicle's own
``time_boot_ms``: trace time t happens at ``epoch_boot_ms + 1000 t``. A head sits at its
cell's centre on the ground; whenever a GLOBAL_POSITION_INT puts the UAV within `range_m`
(horizontal distance) of it, the head offers every unacknowledged event that happened at or
before that report's own time (`uavmon.fly.handover`). The heads read nothing but that
standard message, so they work with the mock, a SITL or any MAVLink vehicle; each report is
exact for its own time_boot_ms, so sparse reports (a stream thinned at a high speedup) only
mean fewer offers, never wrong ones.

`ReplayHeads` is the logic (feed it position reports from anywhere); `HeadsRadio` gives it
its own MAVLink link to the vehicle: a pymavlink connection and a reader thread that asks
for GLOBAL_POSITION_INT at a chosen rate. It announces itself as an onboard component, not a
ground station, so the vehicle's GCS-loss failsafe never mistakes it for one.
"""

from __future__ import annotations

import contextlib
import math
import threading
import time
from bisect import bisect_right
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from uavmon.fly.handover import Handover, HandoverCallback
from uavmon.geo.frame import LocalFrame
from uavmon.mavlink.connstr import parse_connection
from uavmon.mavlink.opener import open_connection
from uavmon.mavlink.wire import mavlink

DEFAULT_RANGE_M = 50.0
HEADS_SYSID = 254  # who the radio says it is on the vehicle's link
HEADS_COMPID = mavlink.MAV_COMP_ID_ONBOARD_COMPUTER
STREAM_ASK_AGAIN_S = 1.0  # wall seconds without a position before asking for the stream again
HEARTBEAT_S = 1.0  # wall seconds between our heartbeats (a UDP vehicle forgets silent peers)


@dataclass
class HeadsStats:
    reports: int = 0  # position reports seen since start()
    offers: int = 0  # handovers offered
    acknowledged: int = 0  # events the UAV took


class ReplayHeads:
    """The heads of one network: per-cell event buffers, and who is within range."""

    def __init__(self, buffers: Sequence[tuple[np.ndarray, np.ndarray]], centres_en: np.ndarray,
                 frame: LocalFrame, range_m: float = DEFAULT_RANGE_M) -> None:
        if not (math.isfinite(range_m) and range_m > 0):
            raise ValueError(f"communication range must be a positive number of metres, got {range_m}")
        if len(buffers) != len(centres_en):
            raise ValueError("one event buffer per head (cell) is needed")
        self._times = [np.asarray(t, dtype=float) for t, _ in buffers]
        self._time_lists = [t.tolist() for t in self._times]
        self._irs = [np.asarray(ir, dtype=float) for _, ir in buffers]
        self._centres = np.asarray(centres_en, dtype=float)
        self.frame = frame
        self.range_m = float(range_m)
        self._lock = threading.Lock()
        self._taken = [0] * len(buffers)
        self._epoch_ms: int | None = None
        self._offset_ms = 0.0  # added to a report's time_boot_ms: the loop's clock across reboots
        self._suspended = False
        self._callback: HandoverCallback | None = None
        self.stats = HeadsStats()

    @classmethod
    def for_scenario(cls, scenario, frame: LocalFrame, range_m: float = DEFAULT_RANGE_M) -> ReplayHeads:
        """Heads holding a `uavmon.sim.Scenario`'s events, at its grid's cell centres."""
        buffers = [(times, irs) for _, times, irs in scenario.cell_buffers]
        return cls(buffers, scenario.grid.centres, frame, range_m)

    # ---- HandoverSource -----------------------------------------------------------------

    def start(self, epoch_boot_ms: int, on_handover: HandoverCallback) -> None:
        """A new flight: the trace restarts at `epoch_boot_ms` with every buffer full."""
        with self._lock:
            self._epoch_ms = int(epoch_boot_ms)
            self._callback = on_handover
            self._offset_ms = 0.0
            self._suspended = False
            self._taken = [0] * len(self._taken)
            self.stats = HeadsStats()

    def acknowledge(self, cell: int, upto_s: float) -> None:
        with self._lock:
            taken = max(self._taken[cell], bisect_right(self._time_lists[cell], upto_s))
            self.stats.acknowledged += taken - self._taken[cell]
            self._taken[cell] = taken

    def stop(self) -> None:
        with self._lock:
            self._epoch_ms = None
            self._callback = None

    def suspend(self) -> None:
        """The vehicle is lost: ignore reports (their clock may be about to start again)."""
        with self._lock:
            self._suspended = True

    def resume(self, boot_offset_ms: float) -> None:
        """The vehicle is back; its reports' time_boot_ms plus `boot_offset_ms` is the flight's
        clock again (more than before if it rebooted). Buffers are kept as they were."""
        with self._lock:
            self._offset_ms = float(boot_offset_ms)
            self._suspended = False

    def handed_over(self) -> set[tuple[int, int]]:
        """(cell, index) of every event acknowledged since `start` (each head drops a prefix)."""
        with self._lock:
            return {(cell, i) for cell, taken in enumerate(self._taken) for i in range(taken)}

    # ---- input --------------------------------------------------------------------------

    def feed_position(self, time_boot_ms: int, lat_e7: int, lon_e7: int) -> Handover | None:
        """One position report of the UAV; offers (and returns) a handover if a head is in range."""
        with self._lock:
            epoch, callback, offset = self._epoch_ms, self._callback, self._offset_ms
            if epoch is None or callback is None or self._suspended:
                return None
            self.stats.reports += 1
        east, north = self.frame.to_en(lat_e7 / 1e7, lon_e7 / 1e7)
        d2 = (self._centres[:, 0] - float(east)) ** 2 + (self._centres[:, 1] - float(north)) ** 2
        cell = int(np.argmin(d2))
        if d2[cell] > self.range_m ** 2:
            return None
        boot_ms = int(time_boot_ms + offset)
        at_s = (boot_ms - epoch) / 1000.0
        with self._lock:
            if self._epoch_ms != epoch or self._suspended:
                return None  # the flight ended, or the vehicle was lost, meanwhile
            lo = self._taken[cell]
            hi = bisect_right(self._time_lists[cell], at_s, lo)
            self.stats.offers += 1
        offer = Handover(cell, at_s, boot_ms, self._times[cell][lo:hi].copy(),
                         self._irs[cell][lo:hi].copy(), lo)
        callback(offer)
        return offer

    def feed(self, msg) -> Handover | None:
        """A pymavlink message from the vehicle: GLOBAL_POSITION_INT is used, the rest ignored."""
        if msg.get_type() != "GLOBAL_POSITION_INT":
            return None
        return self.feed_position(msg.time_boot_ms, msg.lat, msg.lon)

    def pending(self) -> int:
        """Events not yet acknowledged (including those not yet happened)."""
        with self._lock:
            return sum(len(t) - k for t, k in zip(self._time_lists, self._taken, strict=True))


class HeadsRadio:
    """The heads' own MAVLink link to the vehicle (see the module docstring).

    `connection` is a pymavlink connection string towards the vehicle (for the mock, its
    heads link, e.g. ``udpout:127.0.0.1:PORT``); `position_hz` is the GLOBAL_POSITION_INT
    rate asked for, in vehicle (simulated) Hz; `signing_key` signs what the radio sends.
    """

    def __init__(self, heads: ReplayHeads, connection: str, position_hz: float,
                 vehicle_sysid: int | None = None, signing_key: bytes | None = None) -> None:
        self.heads = heads
        self.position_hz = float(position_hz)
        self.vehicle_sysid = vehicle_sysid
        # a TCP or serial link comes back by itself after the vehicle went away (`opener`)
        self.conn = open_connection(parse_connection(connection, "--heads-connect"), HEADS_SYSID,
                                    HEADS_COMPID)
        if signing_key is not None:  # a vehicle that requires signing takes only signed requests
            self.conn.setup_signing(signing_key, sign_outgoing=True,
                                    allow_unsigned_callback=lambda *_: False, link_id=2)
        self._stop = threading.Event()
        self._send_lock = threading.Lock()
        self._last_position_wall = -math.inf
        self._last_ask_wall = -math.inf
        self._last_heartbeat_wall = -math.inf
        self._thread = threading.Thread(target=self._run, name="cluster-heads-radio", daemon=True)
        self._thread.start()

    def _send(self, msg) -> None:
        with self._send_lock:
            self.conn.mav.send(msg)

    def _heartbeat(self) -> None:
        """As any MAVLink component does, 1 Hz: a UDP vehicle learns (and keeps) our address."""
        self._send(self.conn.mav.heartbeat_encode(mavlink.MAV_TYPE_ONBOARD_CONTROLLER,
                                                  mavlink.MAV_AUTOPILOT_INVALID, 0, 0,
                                                  mavlink.MAV_STATE_ACTIVE))
        self._last_heartbeat_wall = time.monotonic()

    def _ask_for_positions(self) -> None:
        mav = self.conn.mav
        self._heartbeat()
        target = self.vehicle_sysid or 0
        self._send(mav.command_long_encode(target, 0, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 0,
                                           float(mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT),
                                           1e6 / self.position_hz, 0, 0, 0, 0, 0))
        self._last_ask_wall = time.monotonic()

    def _run(self) -> None:
        while not self._stop.is_set():
            now = time.monotonic()
            if (now - self._last_position_wall > STREAM_ASK_AGAIN_S
                    and now - self._last_ask_wall > STREAM_ASK_AGAIN_S):
                self._ask_for_positions()
            elif now - self._last_heartbeat_wall >= HEARTBEAT_S:
                self._heartbeat()
            try:
                msg = self.conn.recv_msg()
            except Exception:  # a closed or broken socket: stop quietly
                if self._stop.is_set():
                    return
                time.sleep(0.05)
                continue
            if msg is None:
                self.conn.select(0.05)
                continue
            self._on_message(msg)

    def _on_message(self, msg) -> None:
        if msg.get_type() == "HEARTBEAT" and self.vehicle_sysid is None:
            if msg.autopilot != mavlink.MAV_AUTOPILOT_INVALID and msg.type != mavlink.MAV_TYPE_GCS:
                self.vehicle_sysid = msg.get_srcSystem()
            return
        if msg.get_type() != "GLOBAL_POSITION_INT":
            return
        if self.vehicle_sysid is not None and msg.get_srcSystem() != self.vehicle_sysid:
            return
        self._last_position_wall = time.monotonic()
        self.heads.feed(msg)

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2.0)
        with contextlib.suppress(OSError):
            self.conn.close()
