"""Telemetry streams: which messages each link gets, how often, and what they say.

Intervals are in simulated seconds (a 5 Hz GLOBAL_POSITION_INT is 5 per simulated second),
so a ground station sees the nominal rate on the vehicle's own clock. Each stream is also
capped at `max_wall_hz` messages per wall second: at a huge speedup the simulated rate
degrades gracefully instead of flooding the link. ArduPilot's streams stay off until a ground
station asks (REQUEST_DATA_STREAM or SET_MESSAGE_INTERVAL); PX4 starts its default set.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from sitl_mock.firmware import (
    ID_ATTITUDE,
    ID_EXTENDED_SYS_STATE,
    ID_GLOBAL_POSITION_INT,
    ID_GPS_RAW_INT,
    ID_HEARTBEAT,
    ID_HOME_POSITION,
    ID_MISSION_CURRENT,
    ID_SYS_STATUS,
    ID_SYSTEM_TIME,
    ID_VFR_HUD,
)
from uavmon.mavlink.wire import mavlink

ID_EKF_STATUS_REPORT = 193
ID_BATTERY_STATUS = 147

# REQUEST_DATA_STREAM groups (ArduCopter's STREAM_* lists, the messages this mock has).
DATA_STREAM_GROUPS: dict[int, tuple[int, ...]] = {
    2: (ID_SYS_STATUS, ID_MISSION_CURRENT, ID_GPS_RAW_INT, ID_EXTENDED_SYS_STATE),  # EXTENDED_STATUS
    6: (ID_GLOBAL_POSITION_INT,),  # POSITION
    10: (ID_ATTITUDE,),  # EXTRA1
    11: (ID_VFR_HUD,),  # EXTRA2
    12: (ID_SYSTEM_TIME, ID_EKF_STATUS_REPORT, ID_BATTERY_STATUS),  # EXTRA3
    1: (), 3: (), 4: (),  # RAW_SENSORS, RC_CHANNELS, RAW_CONTROLLER: nothing simulated
}
DATA_STREAM_ALL = 0
STREAMABLE = frozenset({ID_SYS_STATUS, ID_SYSTEM_TIME, ID_GPS_RAW_INT, ID_ATTITUDE,
                        ID_GLOBAL_POSITION_INT, ID_MISSION_CURRENT, ID_VFR_HUD, ID_HOME_POSITION,
                        ID_EXTENDED_SYS_STATE, ID_EKF_STATUS_REPORT, ID_BATTERY_STATUS})
DEFAULT_INTERVAL_HZ: dict[int, float] = {  # what interval 0 ("default rate") means
    ID_SYS_STATUS: 1.0, ID_SYSTEM_TIME: 1.0, ID_GPS_RAW_INT: 1.0, ID_ATTITUDE: 10.0,
    ID_GLOBAL_POSITION_INT: 5.0, ID_MISSION_CURRENT: 1.0, ID_VFR_HUD: 4.0, ID_HOME_POSITION: 0.5,
    ID_EXTENDED_SYS_STATE: 1.0, ID_EKF_STATUS_REPORT: 1.0, ID_BATTERY_STATUS: 1.0,
}

SENSORS = (1 | 2 | 4 | 8 | 32 | 1024 | 2048 | 4096 | 32768 | 2097152)  # gyro..GPS, motors, AHRS...
PREARM_CHECK = 0x10000000  # MAV_SYS_STATUS_PREARM_CHECK: healthy means armable


BURST_S = 0.05  # a stream may catch up this many wall seconds' worth of its cap at once


def aligned(t: float, interval: float) -> float:
    """The first multiple of `interval` at or after `t`: streams of commensurate rates fall due
    together, so one state snapshot serves them all."""
    return math.ceil(t / interval - 1e-9) * interval


@dataclass
class Stream:
    interval_s: float  # simulated
    next_due: float  # simulated
    cap_hz: float  # messages per wall second at most
    tokens: float = 1.0
    refilled_wall: float = -math.inf

    def take(self, wall: float) -> bool:
        """One message's worth of the wall-rate budget (a token bucket), if there is one."""
        capacity = max(1.0, self.cap_hz * BURST_S)
        if self.refilled_wall == -math.inf:
            self.tokens = capacity
        else:
            self.tokens = min(capacity, self.tokens + (wall - self.refilled_wall) * self.cap_hz)
        self.refilled_wall = wall
        if self.tokens >= 1.0:
            self.tokens -= 1.0
            return True
        return False


@dataclass
class StreamTable:
    """The streams of one link, HEARTBEAT (1 Hz, not removable) among them."""

    max_wall_hz: float
    heartbeat_cap_hz: float
    streams: dict[int, Stream] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.streams[ID_HEARTBEAT] = Stream(1.0, 0.0, self.heartbeat_cap_hz)

    def set_rate(self, msg_id: int, hz: float, now: float) -> None:
        if msg_id == ID_HEARTBEAT:
            return  # the heartbeat is the vehicle's, not the GCS's, to change
        if hz <= 0:
            self.streams.pop(msg_id, None)
            return
        interval = 1.0 / hz
        self.streams[msg_id] = Stream(interval, aligned(now, interval), self.max_wall_hz)

    def rate_hz(self, msg_id: int) -> float:
        stream = self.streams.get(msg_id)
        return 0.0 if stream is None else 1.0 / stream.interval_s

    def earliest_due(self) -> float:
        return min((s.next_due for s in self.streams.values()), default=math.inf)

    def pop_due(self, t: float, wall: float, now: float, speedup: float) -> list[int]:
        """The streams due at simulated time `t` that the wall cap lets through. A stream out
        of budget resumes at the simulated time its next token arrives (it thins out, and
        costs nothing meanwhile)."""
        out = []
        for msg_id, s in self.streams.items():
            if s.next_due > t:
                continue
            if s.take(wall):
                out.append(msg_id)
                s.next_due = max(s.next_due + s.interval_s, aligned(t + 1e-9, s.interval_s))
            else:
                token_wall = wall + (1.0 - s.tokens) / s.cap_hz
                s.next_due = aligned(max(now + (token_wall - wall) * speedup, t + 1e-9), s.interval_s)
        return out


@dataclass(frozen=True)
class Snapshot:
    time_boot_ms: int
    unix_usec: int
    lat_e7: int
    lon_e7: int
    alt_amsl_m: float
    rel_alt_m: float
    vel_ned: tuple[float, float, float]
    heading_deg: float
    armed: bool
    custom_mode: int
    base_mode: int
    system_status: int
    landed_state: int
    mission_seq: int
    mission_total: int
    mission_state: int
    in_mission_mode: bool
    home_lat_e7: int
    home_lon_e7: int
    home_alt_m: float
    healthy: bool  # the EKF has an absolute position
    mav_type: int
    autopilot: int
    prearm_ok: bool = True  # the SYS_STATUS pre-arm bit
    gps_fix: int = 3
    gps_sats: int = 12
    position_known: bool = True  # False: ArduCopter reports 0,0 until its GPS has a fix
    home_known: bool = True
    ekf_flags: int | None = None  # EKF_STATUS_REPORT (ArduPilot only)
    mission_mode_off: int = 2  # MISSION_CURRENT.mission_mode outside a mission mode
    battery_known: bool = False  # a simulated pack (`--battery`): BATTERY_STATUS is sent
    battery_mv: int = 12600  # the battery monitor (sitl_mock.battery)
    battery_ca: int = 850
    battery_pct: int = 100
    battery_mah: int = 0
    battery_hj: int = 0


def build(msg_id: int, s: Snapshot) -> mavlink.MAVLink_message | None:
    """One telemetry message from a snapshot (None for ids this mock does not stream)."""
    vn, ve, vd = s.vel_ned
    ground_speed = math.hypot(vn, ve)
    if msg_id == ID_HEARTBEAT:
        return mavlink.MAVLink_heartbeat_message(s.mav_type, s.autopilot, s.base_mode, s.custom_mode,
                                                 s.system_status, 3)
    if msg_id == ID_SYS_STATUS:
        present = SENSORS | PREARM_CHECK
        health = SENSORS if s.healthy else SENSORS & ~(32 | 2097152)
        health |= PREARM_CHECK if s.prearm_ok else 0
        return mavlink.MAVLink_sys_status_message(present, present, health, 250, s.battery_mv, s.battery_ca,
                                                  s.battery_pct, 0, 0, 0, 0, 0, 0)
    if msg_id == ID_BATTERY_STATUS:
        if not s.battery_known:
            return None  # no pack simulated: the old fixed SYS_STATUS readings only
        cells = [s.battery_mv // 6] * 6 + [65535] * 4
        return mavlink.MAVLink_battery_status_message(0, 0, 1, 32767, cells, s.battery_ca, s.battery_mah,
                                                      s.battery_hj, s.battery_pct)
    if msg_id == ID_GPS_RAW_INT:
        if not s.position_known:
            return mavlink.MAVLink_gps_raw_int_message(s.unix_usec, s.gps_fix, 0, 0, 0, 65535, 65535, 0,
                                                       0, s.gps_sats)
        return mavlink.MAVLink_gps_raw_int_message(s.unix_usec, s.gps_fix, s.lat_e7, s.lon_e7,
                                                   int(s.alt_amsl_m * 1000), 121, 200,
                                                   int(ground_speed * 100), int(s.heading_deg * 100) % 36000,
                                                   s.gps_sats)
    if msg_id == ID_GLOBAL_POSITION_INT:
        if not s.position_known:
            return mavlink.MAVLink_global_position_int_message(s.time_boot_ms, 0, 0, 0, 0, 0, 0, 0,
                                                               int(s.heading_deg * 100) % 36000)
        return mavlink.MAVLink_global_position_int_message(
            s.time_boot_ms, s.lat_e7, s.lon_e7, int(s.alt_amsl_m * 1000), int(s.rel_alt_m * 1000),
            int(vn * 100), int(ve * 100), int(vd * 100), int(s.heading_deg * 100) % 36000)
    if msg_id == ID_ATTITUDE:
        yaw = math.radians(s.heading_deg)
        yaw = yaw - 2 * math.pi if yaw > math.pi else yaw
        return mavlink.MAVLink_attitude_message(s.time_boot_ms, 0.0, 0.0, yaw, 0.0, 0.0, 0.0)
    if msg_id == ID_HOME_POSITION:
        if not s.home_known:
            return None
        return mavlink.MAVLink_home_position_message(s.home_lat_e7, s.home_lon_e7, int(s.home_alt_m * 1000),
                                                     0.0, 0.0, 0.0, [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0,
                                                     s.unix_usec)
    if msg_id == ID_EXTENDED_SYS_STATE:
        return mavlink.MAVLink_extended_sys_state_message(0, s.landed_state)
    if msg_id == ID_SYSTEM_TIME:
        return mavlink.MAVLink_system_time_message(s.unix_usec, s.time_boot_ms)
    if msg_id == ID_MISSION_CURRENT:
        return mavlink.MAVLink_mission_current_message(s.mission_seq, s.mission_total, s.mission_state,
                                                       1 if s.in_mission_mode else s.mission_mode_off)
    if msg_id == ID_EKF_STATUS_REPORT:
        if s.ekf_flags is None:
            return None
        variance = 0.02 if s.healthy else 0.0
        return mavlink.MAVLink_ekf_status_report_message(s.ekf_flags, variance, variance, variance,
                                                         variance, 0.0, 0.0)
    if msg_id == ID_VFR_HUD:
        return mavlink.MAVLink_vfr_hud_message(ground_speed, ground_speed, int(s.heading_deg) % 360,
                                               40 if s.armed else 0, s.alt_amsl_m, -vd)
    return None
