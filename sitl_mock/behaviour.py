"""How the autopilot behaves: modes, arming, commands, the mission on board, failsafes.

A part of `MockVehicle` (a mixin over its state): everything here runs under the vehicle's
lock, from the event loop, and talks to ground stations only through the vehicle's
`send`, `broadcast` and `statustext`.
"""

from __future__ import annotations

import math

import numpy as np

from sitl_mock import fence
from sitl_mock.firmware import (
    BEHAVIOUR_HOLD,
    BEHAVIOUR_LAND,
    BEHAVIOUR_MISSION,
    BEHAVIOUR_RTL,
    BEHAVIOUR_TAKEOFF,
    ID_HEARTBEAT,
    ID_HOME_POSITION,
    ID_MISSION_CURRENT,
    MAV_RESULT_ACCEPTED,
    MAV_RESULT_TEMPORARILY_REJECTED,
    SEV_CRITICAL,
    SEV_WARNING,
)
from sitl_mock.kinematics import Vec3, hold
from sitl_mock.telemetry import build
from uavmon.mavlink.wire import mavlink
from uavmon.mission.items import FRAME_GLOBAL, FRAME_GLOBAL_INT, MissionItem, MissionType

ABSOLUTE_FRAMES = (FRAME_GLOBAL, FRAME_GLOBAL_INT)


class PowerCut(Exception):
    """The vehicle loses power (`--power-cut-after-write`): its loop ends where it is raised."""
PREARM_DISPLAY_S = 30.0  # AP_Arming PREARM_DISPLAY_PERIOD


class AutopilotBehaviour:
    """Flight-controller logic; where firmwares differ it asks `self.flavour` (a `Firmware`)."""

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

    # ================================================================== boot (ArduCopter)
    def _advance_boot(self, now: float) -> None:
        """Announce the boot stages reached by `now` as ArduCopter does (sitl_mock.readiness)."""
        if now <= self._boot_checked_t:
            return
        stages = self.readiness.stages_between(self._boot_checked_t, now)
        self._boot_checked_t = now
        if not self.flavour.staged_boot:
            return
        for stage in stages:
            if stage == "init":
                if self.mode != self.flavour.boot_mode:  # init_ardupilot sets the initial mode
                    self._enter_mode(self.flavour.boot_mode, now)
                self.statustext("ArduPilot Ready")
            elif stage == "origin":
                self.statustext("EKF3 IMU0 origin set")
                self.broadcast(build(ID_HOME_POSITION, self.snapshot()))
            elif stage == "position":
                self.statustext("EKF3 IMU0 is using GPS")

    def _report_prearm(self, now: float) -> None:
        """AP_Arming::update: while disarmed and failing, "PreArm: <reason>" every 30 s of
        vehicle time, and at once (4 s apart at most) when the checks go from pass to fail."""
        if not self.flavour.staged_boot or self.armed or not self.readiness.initialised(now):
            return
        ok = self.prearm_ok(now)
        if not ok and self._prearm_passed:
            self._prearm_report_now = True
        self._prearm_passed = ok
        since = now - self._prearm_shown_t
        if ok or not (since > PREARM_DISPLAY_S or (self._prearm_report_now and since > 4.0)):
            return
        self._prearm_report_now = False
        self._prearm_shown_t = now
        why = self._ardupilot_prearm_failure(now)
        if why is not None:
            self.statustext("PreArm: " + why.removeprefix("Arm: "), SEV_CRITICAL)

    # ================================================================== mission host hooks
    def executing_seq(self) -> int | None:
        """PX4: its current item, flying or not; ArduPilot: the nav command it is flying."""
        return self.flavour.executing_seq(self)

    def mission_committed(self, mission_type: int, items: list[MissionItem], current: int | None,
                          changed: tuple[int, int] | None) -> None:
        self.writes_stored += 1
        if self.writes_stored == self.power_cut_after_write:
            raise PowerCut  # stored (the store is written), not yet acknowledged
        if mission_type == MissionType.FENCE:
            self._rebuild_zones()
            return
        if mission_type != MissionType.MISSION:
            return
        now = self.clock.now()
        runner = self.runner
        was_running = runner.running
        if self.flavour.restarts_nav_on_change and was_running and runner.executing is not None:
            self._written_while_flying = runner.executing  # checked on the next loop
        runner.set_items(items)
        self.flavour.mission_replaced(self, items, current, was_running, now)

    def _check_mission_change(self, now: float) -> None:
        """ArduCopter's AUTO, on its next loop after a mission write, flies the waypoint it
        was flying again from where it is, its hold in full (ModeAuto::run). The source
        compares the next three nav commands (AP_Mission_ChangeDetector), but SITL restarts
        on every write seen: an append further ahead, an item rewritten unchanged."""
        seq, self._written_while_flying = self._written_while_flying, None
        runner = self.runner
        if seq is None or self._behaviour() != BEHAVIOUR_MISSION or runner.executing != seq:
            return
        if not runner.in_wp_submode():
            return  # e.g. an AUTO takeoff: nothing said (SITL)
        if runner.restart_current(now):
            self.statustext("Auto mission changed, restarted command", SEV_CRITICAL)
        else:
            self.statustext("Auto mission changed but failed to restart command", SEV_CRITICAL)

    # ================================================================== runner events
    def _on_reached(self, seq: int, t: float) -> None:
        self.reached_log.append((seq, t))
        self.flavour.on_reached(self, seq, t)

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

    def _flush_reached(self) -> None:
        pending, self._reached_pending = self._reached_pending, None
        if pending is not None:
            self.broadcast(mavlink.MAVLink_mission_item_reached_message(pending[0]))

    def _on_item_started(self, seq: int, item: MissionItem) -> None:
        self.flavour.on_item_started(self, seq, item)

    def _on_current_changed(self, seq: int) -> None:
        self._flush_reached()
        self.store.current_seq = seq
        snap = self.snapshot()
        self.broadcast(build(ID_MISSION_CURRENT, snap))

    def _on_mission_complete(self, t: float) -> None:
        self._flush_reached()
        self.flavour.on_mission_complete(self, t)
        self.broadcast(build(ID_MISSION_CURRENT, self.snapshot()))

    def _on_touchdown(self, t: float) -> None:
        self.flavour.on_touchdown(self, t)

    def _start_disarm_timer(self, duration_s: float, floor_s: float) -> None:
        """Disarm after `duration_s` on the ground. Before a first takeoff the wall floor gives a
        ground station time to start the mission; after a landing nothing needs waiting for."""
        self._disarm_timer.duration_s = duration_s
        self._disarm_timer.floor_s = floor_s
        self._disarm_timer.start()

    # ================================================================== modes
    def _behaviour(self, mode: str | None = None) -> str:
        return self.flavour.mode_behaviour.get(mode or self.mode, BEHAVIOUR_HOLD)

    def _heartbeat_now(self) -> None:
        """ArduPilot sends a HEARTBEAT at once when its mode or arming state changes."""
        if self.flavour.heartbeat_on_change:
            self.broadcast(build(ID_HEARTBEAT, self.snapshot()))

    def set_mode_number(self, custom_mode: int) -> int:
        name = self.flavour.mode_name(int(custom_mode))
        if name is None:
            return self.flavour.unknown_mode_result
        return self.set_mode_name(name)

    def set_mode_name(self, name: str) -> int:
        if name == self.mode and self.flavour.same_mode_is_noop:
            return MAV_RESULT_ACCEPTED
        refusals = self.flavour.mode_refusals(self, name)
        for text, severity in refusals:
            self.statustext(text, severity)
        if refusals:
            return self.flavour.mode_refused_result
        self._enter_mode(name, self.clock.now())
        return MAV_RESULT_ACCEPTED

    def _enter_mode(self, name: str, now: float) -> None:
        previous = self._behaviour()
        self.mode = name
        self.flavour.mode_entered(self, name, now)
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
                self._takeoff_then_hold(now, self.params["MIS_TAKEOFF_ALT"])
        else:
            self.flight.stop(now, "hold")
        self._heartbeat_now()

    def _maybe_start_mission(self, now: float) -> None:
        """Fly the mission if allowed: armed, and for ArduPilot on the ground, auto-armed.
        ArduPilot runs its mission as soon as it is in AUTO, even disarmed: it holds the first
        nav command ("Mission: 1 Takeoff") until it may fly."""
        if self.runner.running:
            return
        waits = self.flavour.mission_waits_in_auto
        if waits and (not self.armed or (self.flight.landed and not self.auto_armed)):
            self.runner.begin(now)  # waits for arming and MISSION_START (no throttle stick here)
            return
        if not self.armed:
            return
        self.runner.start(now)

    def _update_auto_state(self, now: float) -> None:
        if self.armed and not self.flight.landed:
            self.auto_armed = True

    # ================================================================== commands
    def _ekf_ready(self) -> bool:
        """The EKF has an absolute position (PX4: all pre-arm checks pass)."""
        return self.readiness.position_ok(self.clock.now())

    def needs_position(self, mode: str | None = None) -> bool:
        return (mode or self.mode) in self.flavour.position_modes

    def prearm_ok(self, t: float) -> bool:
        """The SYS_STATUS pre-arm bit at vehicle time `t`, for the mode the vehicle is in."""
        if self.flavour.staged_boot:
            return self._ardupilot_prearm_failure(t) is None
        return self.readiness.prearm_ok(t, True)

    def _ardupilot_prearm_failure(self, t: float) -> str | None:
        """The first failing pre-arm check, as the arm command's text ("Arm: ...")."""
        why = self.readiness.arm_refusal(t, self.needs_position())
        if why is None and self._behaviour() == BEHAVIOUR_MISSION and not self.runner.has_mission:
            why = "Arm: Mode requires mission"
        return why or self.flavour.airframe_prearm_failure(self)

    def arm(self, force: bool = False) -> int:
        if self.armed:
            return MAV_RESULT_ACCEPTED
        if not force:
            why = self.flavour.arm_refusal(self)
            if why is not None:
                self.statustext(why, SEV_CRITICAL)
                return self.flavour.arm_refused_result
        now = self.clock.now()
        self.armed = True
        self.auto_armed = False
        self.flight.stop(now)
        if self.flavour.preflight_disarm_param is not None:
            self._start_disarm_timer(self.params[self.flavour.preflight_disarm_param],
                                     self.timing.disarm_floor_s)
        self.statustext(self.flavour.arm_text)
        if self.flavour.resets_home_on_arm:  # home is reset to where it arms, and sent
            self.broadcast(build(ID_HOME_POSITION, self.snapshot()))
        self._heartbeat_now()
        if self._behaviour() == BEHAVIOUR_MISSION and self.flavour.arming_starts_mission:
            self._maybe_start_mission(now)
        return MAV_RESULT_ACCEPTED

    def disarm(self, force: bool = False) -> int:
        if not self.armed:
            return MAV_RESULT_ACCEPTED
        if not self.flight.landed and not force:
            if self.flavour.disarm_in_air_text:
                self.statustext(self.flavour.disarm_in_air_text, SEV_CRITICAL)
            return self.flavour.disarm_in_air_result
        self._disarm_now(self.flavour.disarm_text)
        return MAV_RESULT_ACCEPTED

    def _disarm_now(self, text: str, report: bool = True) -> None:
        """Disarm; `report`: ArduPilot's MISSION_CURRENT and HEARTBEAT follow at once."""
        now = self.clock.now()
        if not self.armed:
            return
        self._flush_reached()
        self.armed = False
        self.auto_armed = False
        self._disarm_timer.stop()
        self.runner.pause(now)
        if self.flavour.disarm_resets_mission:
            self.runner.reset()  # AP_Arming::disarm resets the mission
        if not self.flight.landed:  # forced disarm in the air: it falls
            e, n, _ = self.flight.position(now)
            self.flight.leg = hold(now, (e, n, 0.0))
            self.flight.landed = True
        self.flight.stop(now)
        self.statustext(text)
        if report and self.flavour.reports_disarm_at_once:
            self.broadcast(build(ID_MISSION_CURRENT, self.snapshot()))
            self._heartbeat_now()

    def _check_auto_disarm(self, now: float) -> None:
        if not self.armed or not self.flight.landed or self.flight.activity == "takeoff":
            self._disarm_timer.stop()
            return
        if self._disarm_timer.expired():
            self._disarm_now(self.flavour.auto_disarm_text)

    def takeoff_command(self, alt: float) -> int:
        return self.flavour.takeoff_command(self, alt)

    def _takeoff_then_hold(self, now: float, rel_alt: float) -> None:
        """Climb to `rel_alt` above home where it is, then hold (PX4's AUTO.TAKEOFF)."""
        def done(t: float) -> None:
            self._enter_mode(self.flavour.hold_mode, t)
        self.flight.takeoff(now, max(rel_alt, 1.0), done)

    def mission_start(self, first: int, last: int = 0) -> int:
        return self.flavour.mission_start(self, first, last)

    def set_mission_current(self, seq: int) -> int:
        now = self.clock.now()
        count = len(self.runner.items)
        if not (self.runner.first_seq <= seq < count or (seq == 0 and count > self.runner.first_seq)):
            self.statustext(self.flavour.current_out_of_range_text, SEV_WARNING)
            return self.flavour.current_out_of_range_result
        seq = max(seq, self.runner.first_seq)
        if self.protocol.upload is not None and self.flavour.current_refused_while_uploading:
            self.statustext("WPM: IGN WP CURR CMD: Busy", SEV_CRITICAL)
            return MAV_RESULT_TEMPORARILY_REJECTED
        self.runner.set_current(now, seq)
        if self._behaviour() == BEHAVIOUR_MISSION and not self.runner.running:
            self._maybe_start_mission(now)
        return MAV_RESULT_ACCEPTED

    def reposition(self, lat: float, lon: float, alt: float, speed: float) -> int:
        now = self.clock.now()
        if not self.armed or self.flight.landed or not (math.isfinite(lat) and math.isfinite(lon)):
            return self.flavour.reposition_refused_result
        if self.flavour.reposition_mode not in (None, self.mode):
            return self.flavour.reposition_refused_result
        if self.flavour.reposition_enters_hold:
            self._enter_mode(self.flavour.hold_mode, now)
        e, n = self._en_of(lat, lon)
        up = alt - self.home[2] if math.isfinite(alt) else self.flight.position(now)[2]
        if speed > 0:
            self.flight.perf.cruise = speed
        self.flight.goto(now, (e, n, up), self.flavour.acceptance_default(self.params), 0.0,
                         lambda t: self.flight.settle(t))
        return MAV_RESULT_ACCEPTED

    def _on_position_target(self, msg: mavlink.MAVLink_message) -> None:
        flying_guided = self.mode == "GUIDED" and self.armed and not self.flight.landed
        if self.flavour.follows_position_targets and flying_guided:
            now = self.clock.now()
            e, n = self._en_of(msg.lat_int / 1e7, msg.lon_int / 1e7)
            self.flight.goto(now, (e, n, float(msg.alt)), self.flavour.acceptance_default(self.params), 0.0,
                             lambda t: self.flight.settle(t))

    # ================================================================== failsafe
    def _check_battery(self, now: float) -> None:
        """The pack drained up to `now`; a low-battery failsafe level reached in flight says
        so and, if its action is set, returns or lands (sitl_mock.battery)."""
        self.battery.advance(self.flight.leg, now)
        if not self.armed:
            return
        due = self.battery.failsafe_due()
        if due is None:
            return
        level, action = due
        self.statustext(self.battery.failsafe_text(level), SEV_WARNING)
        if action and not self.flight.landed:
            mode = self.flavour.rtl_mode if action == "rtl" else self.flavour.land_mode
            if self.mode != mode:
                self._enter_mode(mode, now)

    def _check_failsafe(self, now: float) -> None:
        if self.in_failsafe and self._failsafe_action_timer.expired():
            self._failsafe_action_timer.stop()
            self.statustext("Failsafe: returning to launch", SEV_CRITICAL)
            self._enter_mode(self.flavour.rtl_mode, now)
            return
        if (not self.gcs_failsafe or not self.flavour.gcs_failsafe_enabled(self.params)
                or not self._gcs_seen or self.in_failsafe or not self.armed
                or self.flight.landed or not self._failsafe_timer.expired()):
            return
        self.in_failsafe = True
        self.flavour.gcs_failsafe(self, now)
