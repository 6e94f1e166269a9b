"""`Vehicle`: the ground station's whole view of one autopilot, whatever its flavour.

    from uavmon.mavlink import Vehicle, FlightMode
    with Vehicle.connect("udpin:0.0.0.0:14550", tlog="flight.tlog") as vehicle:
        vehicle.upload_mission(items, verify=True)      # items numbered 0.., no home item
        vehicle.start_mission()                         # arms when ready, then flies AUTO
        vehicle.wait_reached(len(items) - 1, timeout_s=600)
        vehicle.return_to_launch()

Everything above this class sees the same behaviour from ArduPilot, PX4 or a generic
MAVLink vehicle (see `flavour`): the same item numbering, the same `FlightMode`s, the same
takeoff and mission start. Waits on vehicle behaviour run on vehicle time (`deadline`).
Failures are `uavmon.mavlink.errors` types, all `OperationFailed`.

Threading: the link's reader thread updates `telemetry` and wakes waiters; the methods
here block the calling thread only. Use one thread for transfers and commands at a time
(they share the link's answers; two concurrent uploads of one list make no sense anyway).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

from uavmon.geo.frame import LocalFrame
from uavmon.mavlink.commands import Commands, CommandSettings
from uavmon.mavlink.connstr import ConnectionSpec
from uavmon.mavlink.deadline import Deadline, wall_now
from uavmon.mavlink.errors import CommandRejected, LinkTimeout, ModeUnavailable
from uavmon.mavlink.flavour import ArduPilot, FlightMode, flavour_for
from uavmon.mavlink.link import Link
from uavmon.mavlink.mission_protocol import MissionProtocol, Progress, TransferSettings
from uavmon.mavlink.mission_transfers import MissionDownload, MissionTransfers
from uavmon.mavlink.signing import SigningKey
from uavmon.mavlink.streams import request_streams
from uavmon.mavlink.telemetry import Reached, Telemetry, TelemetryState
from uavmon.mavlink.wire import mavlink
from uavmon.mission.items import MissionItem, MissionType

CONFIRM_S = 3.0  # vehicle seconds for a mode/arm change to show in HEARTBEAT (1 Hz)
ARM_RETRY_S = 1.0
FORCE_DISARM_MAGIC = 21196.0
_STREAM_RETRY_S = (3.0, 6.0, 12.0, 30.0)


class Vehicle:
    """A connected vehicle (make one with `Vehicle.connect`)."""

    def __init__(self, link: Link, *, telemetry_rate_hz: float = 4.0,
                 transfer: TransferSettings | None = None,
                 command_settings: CommandSettings | None = None) -> None:
        identity = link.vehicle
        if identity is None:
            raise LinkTimeout("Vehicle needs a link that has seen a vehicle heartbeat")
        self.link = link
        self.identity = identity
        self.flavour = flavour_for(identity.autopilot, identity.mav_type)
        self.telemetry = Telemetry(link, self.flavour)
        self.commands = Commands(link, self.telemetry, command_settings)
        self.protocol = MissionProtocol(link, transfer)
        self.missions = MissionTransfers(self.protocol, self.commands, self.telemetry, self.flavour)
        self.telemetry_rate_hz = telemetry_rate_hz
        self._streams_asked_wall = wall_now()
        self._stream_retry = 0
        request_streams(link, self.flavour, telemetry_rate_hz)
        link.on_regained(self._on_regained)
        link.add_periodic(self._watch_streams)

    @classmethod
    def connect(cls, connection: str | ConnectionSpec, *, timeout_s: float = 15.0,
                source_system: int = 255, target_system: int | None = None,
                tlog: str | None = None, signing_key: SigningKey | None = None,
                telemetry_rate_hz: float = 4.0, heartbeat_timeout_s: float = 3.0,
                transfer: TransferSettings | None = None,
                command_settings: CommandSettings | None = None) -> Vehicle:
        """Open `connection`, wait up to `timeout_s` for a vehicle heartbeat, ask for telemetry.

        Raises `BadInput` for a malformed connection string, `OperationFailed` if it cannot
        be opened, `LinkTimeout` if no vehicle answers.
        """
        link = Link.open(connection, source_system=source_system, target_system=target_system,
                         tlog=tlog, signing_key=signing_key, heartbeat_timeout_s=heartbeat_timeout_s)
        try:
            link.wait_vehicle(timeout_s)
            return cls(link, telemetry_rate_hz=telemetry_rate_hz, transfer=transfer,
                       command_settings=command_settings)
        except BaseException:
            link.close()
            raise

    # ---- identity and state -----------------------------------------------------------

    @property
    def description(self) -> str:
        return f"{self.flavour.name} (system {self.identity.sysid}, component {self.identity.compid})"

    @property
    def connected(self) -> bool:
        """False while the vehicle's heartbeat is lost."""
        return self.link.vehicle_connected

    @property
    def keeps_current_item_on_upload(self) -> bool:
        """True if a mission change lets the item being flown run to its end (hold included)
        before the new list takes over; False if the vehicle starts again at the upload's
        `current` item (see `flavour`)."""
        return self.flavour.keeps_current_item_on_upload

    @property
    def vehicle_time_s(self) -> float:
        return self.link.clock.now_s()

    def snapshot(self) -> TelemetryState:
        return self.telemetry.snapshot()

    def _on_regained(self, rebooted: bool) -> None:
        request_streams(self.link, self.flavour, self.telemetry_rate_hz)
        self._streams_asked_wall = wall_now()
        if rebooted:
            self.missions.forget()

    def _watch_streams(self) -> None:
        """Ask again for telemetry when positions stop while heartbeats go on."""
        if not self.link.vehicle_connected:
            return
        last = self.telemetry.last_message_wall.get("GLOBAL_POSITION_INT")
        now = wall_now()
        if last is not None and now - last < 2.0:
            self._stream_retry = 0
            return
        wait = _STREAM_RETRY_S[min(self._stream_retry, len(_STREAM_RETRY_S) - 1)]
        if now - self._streams_asked_wall >= wait:
            request_streams(self.link, self.flavour, self.telemetry_rate_hz)
            self._streams_asked_wall = now
            self._stream_retry += 1

    # ---- missions ---------------------------------------------------------------------

    def upload_mission(self, items: Sequence[MissionItem], mission_type: int = MissionType.MISSION,
                       *, verify: bool = False, home: MissionItem | None = None,
                       current: int | None = None, progress: Progress | None = None) -> None:
        """Replace the vehicle's list (see `MissionTransfers.upload`)."""
        self.missions.upload(items, mission_type, verify=verify, home=home, current=current,
                             progress=progress)

    def download_mission(self, mission_type: int = MissionType.MISSION, *,
                         progress: Progress | None = None) -> MissionDownload:
        return self.missions.download(mission_type, progress=progress)

    def clear_mission(self, mission_type: int = MissionType.MISSION) -> None:
        self.missions.clear(mission_type)

    def set_current(self, seq: int) -> None:
        self.missions.set_current(seq)

    def append_mission(self, items: Sequence[MissionItem], *, progress: Progress | None = None,
                       replace_last: MissionItem | None = None) -> list[MissionItem]:
        """Add items after the mission on board, without stopping it; returns the whole list
        (`replace_last`: rewrite the last item on board in the same write)."""
        return self.missions.append(items, progress=progress, replace_last=replace_last)

    # ---- flight -----------------------------------------------------------------------

    def wait_until(self, predicate, timeout_s: float, what: str) -> TelemetryState:
        return self.telemetry.wait_until(predicate, timeout_s, what)

    def not_ready_reason(self) -> str | None:
        """Why the vehicle is not ready to arm yet, from what it reports (None: try it)."""
        s = self.telemetry.snapshot()
        if s.prearm_ok is False:
            return "its pre-arm checks are failing"
        if s.ekf_position_ok is False:
            return "its EKF has no absolute position yet"
        if s.gps_fix_type is not None and s.gps_fix_type < 3:
            return f"GPS fix type {s.gps_fix_type} (needs a 3D fix)"
        if s.position is not None and s.position.lat_deg == 0 and s.position.lon_deg == 0:
            return "it has no position estimate yet"
        return None

    def arm(self, timeout_s: float = 60.0, on_wait: Callable[[str], None] | None = None) -> None:
        """Arm, waiting (vehicle time) until the vehicle is ready and accepts.

        A refusal is retried every second of vehicle time until `timeout_s`; the error then
        carries the vehicle's last reason (its STATUSTEXT). `on_wait` hears, once per new
        reason, why the vehicle is not armed yet (for a person watching).
        """
        if self.telemetry.armed:
            return
        deadline = Deadline(timeout_s, self.link.clock)
        reason: str | None = None
        result = "not ready"
        attempts = 0
        since = self.vehicle_time_s
        told = None
        while True:
            waiting_for = self.not_ready_reason()
            if waiting_for is None:
                attempts += 1
                try:
                    self.commands.long(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, [1.0])
                except CommandRejected as rejected:
                    reason, result = rejected.reason, rejected.result
                else:
                    try:
                        self.telemetry.wait_until(lambda s: s.armed, CONFIRM_S,
                                                  "the vehicle to report armed")
                        return
                    except LinkTimeout:
                        reason = "it accepted the command but did not report armed"
            else:
                reason = waiting_for
            if on_wait is not None and reason and reason != told:
                on_wait(f"waiting to arm: {reason}")
                told = reason
            if deadline.expired():
                texts = [t.text for t in self.telemetry.statustexts_since(since)
                         if t.severity <= mavlink.MAV_SEVERITY_WARNING]
                if texts and waiting_for is not None:
                    reason = f"{reason}; last message: {texts[-1]}"
                raise CommandRejected("arm", f"{result} within {deadline.describe()}", reason,
                                      attempts)
            try:
                self.telemetry.wait_until(lambda s: s.armed, ARM_RETRY_S, "armed")
                return  # armed by someone else meanwhile
            except LinkTimeout:
                continue

    def disarm(self, force: bool = False) -> None:
        params = [0.0, FORCE_DISARM_MAGIC if force else 0.0]
        self.commands.long(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, params)
        self.telemetry.wait_until(lambda s: not s.armed, CONFIRM_S, "the vehicle to disarm")

    def set_mode(self, mode: FlightMode) -> None:
        """Switch to `mode` and wait until the HEARTBEAT shows it."""
        wanted = self.flavour.custom_mode_value(mode)  # raises ModeUnavailable if none
        if self.telemetry.custom_mode == wanted:
            return
        p1, p2, p3 = self.flavour.set_mode_params(mode)
        armed_flag = mavlink.MAV_MODE_FLAG_SAFETY_ARMED if self.telemetry.armed else 0
        try:
            self.commands.long(mavlink.MAV_CMD_DO_SET_MODE, [float(int(p1) | armed_flag), p2, p3])
        except CommandRejected as rejected:
            if rejected.result != "MAV_RESULT_UNSUPPORTED":
                raise
            self.link.send(self.link.mav.set_mode_encode(
                self.identity.sysid, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | armed_flag, wanted))
        try:
            self.telemetry.wait_until(lambda s: s.custom_mode == wanted, CONFIRM_S,
                                      f"mode {mode.name}")
        except LinkTimeout:
            raise ModeUnavailable(f"the vehicle accepted mode {self.flavour.mode_name(wanted)} but "
                                  f"still reports {self.telemetry.mode_name or 'no mode'}") from None

    def takeoff(self, altitude_m: float, *, wait: bool = True, timeout_s: float | None = None,
                arm_timeout_s: float = 60.0) -> None:
        """Arm if needed and climb to `altitude_m` above home (waits unless `wait=False`)."""
        flavour = self.flavour
        if isinstance(flavour, ArduPilot) and flavour.mav_type == mavlink.MAV_TYPE_FIXED_WING:
            raise ModeUnavailable("ArduPlane takes off from a mission's NAV_TAKEOFF item, "
                                  "not from a takeoff command")
        if isinstance(flavour, ArduPilot):
            self.set_mode(FlightMode.GUIDED)
        self.arm(arm_timeout_s)
        target = altitude_m
        if flavour.takeoff_altitude_is_amsl:
            target = self._home_amsl() + altitude_m
        nan = math.nan
        params = [0.0, 0.0, 0.0, nan, nan, nan, target] if flavour.takeoff_altitude_is_amsl else \
            [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, target]
        self.commands.long(mavlink.MAV_CMD_NAV_TAKEOFF, params)
        if wait:
            # Done when high enough and out of any takeoff mode (PX4 leaves AUTO.TAKEOFF for
            # AUTO.LOITER when it considers the takeoff complete; a command sent before that
            # would be overridden by the switch).
            tol = max(0.5, 0.05 * altitude_m)
            self.telemetry.wait_until(
                lambda s: s.position is not None and s.position.rel_alt_m >= altitude_m - tol
                and s.mode is not FlightMode.TAKEOFF,
                timeout_s or 30.0 + 2.0 * altitude_m, f"takeoff to {altitude_m:g} m")

    def _home_amsl(self) -> float:
        s = self.telemetry.snapshot()
        if s.home is not None:
            return s.home.alt_amsl_m
        if s.position is not None:
            return s.position.alt_amsl_m - s.position.rel_alt_m
        raise LinkTimeout("no home or position yet to compute the takeoff altitude above sea level")

    def start_mission(self, from_seq: int | None = None, *, arm_timeout_s: float = 60.0,
                      on_wait: Callable[[str], None] | None = None) -> None:
        """Fly the uploaded mission (from item `from_seq` if given), arming first if needed
        (ArduCopter: in GUIDED, since AUTO is not an armable mode; MISSION_START then takes
        off from the mission's NAV_TAKEOFF)."""
        if from_seq is not None:
            self.set_current(from_seq)
        if not self.telemetry.armed:
            if isinstance(self.flavour, ArduPilot):
                self.set_mode(FlightMode.GUIDED)  # AUTO is not an armable mode on ArduCopter
            self.arm(arm_timeout_s, on_wait)
        if self.flavour.start_mission_with_command:
            self.commands.long(mavlink.MAV_CMD_MISSION_START, [0.0, 0.0])
            if isinstance(self.flavour, ArduPilot):
                wanted = self.flavour.custom_mode_value(FlightMode.MISSION)
                self.telemetry.wait_until(lambda s: s.custom_mode == wanted, CONFIRM_S, "mode AUTO")
        else:
            self.set_mode(FlightMode.MISSION)

    def goto(self, lat_deg: float, lon_deg: float, altitude_m: float, *,
             speed_mps: float | None = None, wait: bool = False, radius_m: float = 2.0,
             timeout_s: float = 600.0) -> None:
        """Fly to a point (altitude above home) outside any mission: MAV_CMD_DO_REPOSITION as
        COMMAND_INT (exact int 1e7 position, AMSL frame so no autopilot has to guess), in
        GUIDED on ArduPilot (PX4 switches to hold by itself). Waits for arrival if `wait`."""
        if isinstance(self.flavour, ArduPilot):
            self.set_mode(FlightMode.GUIDED)
        amsl = self._home_amsl() + altitude_m
        speed = -1.0 if speed_mps is None else float(speed_mps)
        self.commands.int_(mavlink.MAV_CMD_DO_REPOSITION,
                           [speed, float(mavlink.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE), 0.0, math.nan],
                           x=round(lat_deg * 1e7), y=round(lon_deg * 1e7), z=amsl,
                           frame=mavlink.MAV_FRAME_GLOBAL_INT)
        if wait:
            target = LocalFrame(lat_deg, lon_deg)

            def arrived(s: TelemetryState) -> bool:
                if s.position is None:
                    return False
                east, north = target.to_en(s.position.lat_deg, s.position.lon_deg)
                return math.hypot(float(east), float(north)) <= radius_m and \
                    abs(s.position.rel_alt_m - altitude_m) <= max(radius_m, 0.05 * altitude_m)

            self.telemetry.wait_until(arrived, timeout_s, f"arrival at {lat_deg:.7f}, {lon_deg:.7f}")

    def reset_battery(self, percentage: float = 100.0, mask: int = 1) -> None:
        """A fresh pack: MAV_CMD_BATTERY_RESET (param1 the battery mask, param2 the charge
        in percent), as ArduPilot's GCS_MAVLINK::handle_command_battery_reset takes it."""
        self.commands.long(mavlink.MAV_CMD_BATTERY_RESET, [float(mask), float(percentage)])

    def return_to_launch(self) -> None:
        self._mode_or_command(FlightMode.RTL, mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH)

    def land(self) -> None:
        self._mode_or_command(FlightMode.LAND, mavlink.MAV_CMD_NAV_LAND)

    def _mode_or_command(self, mode: FlightMode, command: int) -> None:
        try:
            self.flavour.custom_mode_value(mode)
        except ModeUnavailable:
            self.commands.long(command, [0.0] * 7)
            return
        self.set_mode(mode)

    # ---- waits on vehicle behaviour ---------------------------------------------------

    def wait_altitude(self, altitude_m: float, *, timeout_s: float = 60.0,
                      tolerance_m: float | None = None) -> TelemetryState:
        """Until the height above home is within tolerance of `altitude_m` (or above it)."""
        tol = max(0.5, 0.05 * altitude_m) if tolerance_m is None else tolerance_m
        return self.telemetry.wait_until(
            lambda s: s.position is not None and s.position.rel_alt_m >= altitude_m - tol,
            timeout_s, f"altitude {altitude_m:g} m")

    def wait_reached(self, seq: int, *, timeout_s: float = 600.0) -> Reached:
        """Until MISSION_ITEM_REACHED for item `seq` (caller numbering)."""
        state = self.telemetry.wait_until(lambda s: any(r.seq == seq for r in s.reached),
                                          timeout_s, f"mission item {seq} reached")
        return next(r for r in state.reached if r.seq == seq)

    def wait_current(self, seq: int, *, timeout_s: float = 60.0) -> TelemetryState:
        return self.telemetry.wait_until(lambda s: s.mission_current == seq, timeout_s,
                                         f"mission item {seq} current")

    def wait_disarmed(self, *, timeout_s: float = 600.0) -> TelemetryState:
        return self.telemetry.wait_until(lambda s: not s.armed, timeout_s, "disarmed")

    # ---- lifetime ---------------------------------------------------------------------

    def close(self) -> None:
        self.link.close()

    def __enter__(self) -> Vehicle:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
