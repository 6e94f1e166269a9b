"""What the vehicle tells its ground stations unprompted or on request: streams, identity.

A part of `MockVehicle` (a mixin over its state), kept apart so each file has one job.
"""

from __future__ import annotations

import math

from sitl_mock.firmware import (
    BEHAVIOUR_HOLD,
    BEHAVIOUR_MISSION,
    ID_HEARTBEAT,
    MAV_RESULT_ACCEPTED,
    MAV_RESULT_UNSUPPORTED,
)
from sitl_mock.mission_runner import (
    MISSION_STATE_NO_MISSION,
    MISSION_STATE_NOT_STARTED,
    MISSION_STATE_PAUSED,
)
from sitl_mock.telemetry import (
    DATA_STREAM_ALL,
    DATA_STREAM_GROUPS,
    DEFAULT_INTERVAL_HZ,
    STREAMABLE,
    Snapshot,
    StreamTable,
    build,
)
from sitl_mock.transport import Peer
from uavmon.mavlink.wire import mavlink

FLAG_CUSTOM = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
FLAG_STABILIZE = mavlink.MAV_MODE_FLAG_STABILIZE_ENABLED
FLAG_ARMED = mavlink.MAV_MODE_FLAG_SAFETY_ARMED
MAX_STREAM_INSTANTS_PER_ROUND = 5000  # bounds one loop round's catch-up after a stall


class TelemetryOut:
    """Streams per link, the state snapshot they are built from, requested messages."""

    def streams_for(self, peer: Peer) -> StreamTable:
        return self.streams[peer.link.index]

    def _send_streams(self, now: float) -> None:
        """Send every stream message due by `now`, in simulated-time order, each describing the
        vehicle at its own due time: the flight is advanced to that instant first, so a burst
        after a slow loop round still carries evenly spaced, exact positions."""
        wall = self.clock.wall()
        speedup = self.clock.speedup
        for _ in range(MAX_STREAM_INSTANTS_PER_ROUND):
            t = min((table.earliest_due() for table in self.streams.values()), default=math.inf)
            if t > now:
                return
            self.flight.advance(t)
            snap: Snapshot | None = None
            for link in self.links:
                due = self.streams[link.index].pop_due(t, wall, now, speedup)
                if not due or not link.peers:
                    continue
                snap = snap or self._take_snapshot(t)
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
        vendor, product = self.flavour.usb_ids
        return mavlink.MAVLink_autopilot_version_message(
            self.flavour.capabilities, self.flavour.firmware_version, 0, 0, 0, list(b"5afe17a1"),
            [0] * 8, [0] * 8, vendor, product, 0x4D4F434B00000000 | self.sysid)

    def snapshot(self) -> Snapshot:
        """The vehicle's state for telemetry, now."""
        return self._take_snapshot(self.clock.now())

    def _take_snapshot(self, now: float) -> Snapshot:
        e, n, up = self.flight.position(now)
        ve, vn, vu = self.flight.velocity(now)
        lat, lon = self.frame.to_latlon(e, n)
        heading = self.flight.heading_deg(now)
        if heading is not None:
            self._last_heading = heading
        total, seq, state = self._mission_progress_numbers()
        ready = self.readiness
        battery = self.battery
        battery.advance(self.flight.leg, now)
        pack = {} if battery.pack is None else dict(  # none: the old fixed readings
            battery_known=True, battery_mv=round(1000 * battery.voltage_v),
            battery_ca=round(100 * battery.current_a), battery_pct=battery.remaining_pct,
            battery_mah=round(battery.consumed_mah), battery_hj=round(36.0 * battery.used_wh))
        return Snapshot(
            time_boot_ms=self.clock.time_boot_ms(now), unix_usec=self.clock.unix_usec(now),
            lat_e7=round(float(lat) * 1e7), lon_e7=round(float(lon) * 1e7),
            alt_amsl_m=self.home[2] + up, rel_alt_m=up, vel_ned=(vn, ve, -vu),
            heading_deg=getattr(self, "_last_heading", 0.0), armed=self.armed,
            custom_mode=self.flavour.modes[self.mode], base_mode=self._base_mode(),
            system_status=self._system_status(now), landed_state=self.flight.landed_state(),
            mission_seq=seq, mission_total=total, mission_state=state,
            in_mission_mode=self._behaviour() == BEHAVIOUR_MISSION,
            home_lat_e7=round(self.home[0] * 1e7), home_lon_e7=round(self.home[1] * 1e7),
            home_alt_m=self.home[2], healthy=ready.position_ok(now), mav_type=self.flavour.mav_type,
            autopilot=self.flavour.autopilot, prearm_ok=self.prearm_ok(now),
            **self.flavour.gps_report(ready, now), **pack)

    def _mission_progress_numbers(self) -> tuple[int, int, int]:
        """MISSION_CURRENT's total, seq and mission_state. ArduPilot counts without home,
        reports the loaded nav command (0 when none: after boot, an upload or a disarm) and
        knows no PAUSED (a stopped mission is NOT_STARTED)."""
        runner = self.runner
        count = len(runner.items)
        if self.flavour.home_at_seq0:
            state = runner.state
            if count <= 1:
                state = MISSION_STATE_NO_MISSION
            elif state == MISSION_STATE_PAUSED:
                state = MISSION_STATE_NOT_STARTED
            seq = runner.current if count > 1 and runner.nav_loaded else 0
            return max(count - 1, 0), seq, state
        return (count if count > 0 else 65535), runner.current, runner.state

    def _base_mode(self) -> int:
        guided = self._behaviour() != BEHAVIOUR_HOLD or self.mode.startswith("AUTO") or self.mode == "GUIDED"
        flags = FLAG_CUSTOM | FLAG_STABILIZE | self.flavour.base_mode_flags(guided)
        if self.armed:
            flags |= FLAG_ARMED
        return flags

    def _system_status(self, now: float) -> int:
        return self.flavour.system_status(self, now)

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
