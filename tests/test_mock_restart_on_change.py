"""ArduCopter restarts the nav command it flies when the mission ahead of it changes (issue 12).

Recorded on ArduCopter 4.7 SITL (`tests/fixtures/sitl/sessions/restart_on_change.json`): an item
appended with MISSION_WRITE_PARTIAL_LIST while AUTO flies a waypoint makes the firmware say
"Auto mission changed, restarted command" (CRITICAL) after "Mission: 2 WP", and fly that
waypoint again from where it is: en route it goes on to the same waypoint (nothing is
skipped), holding it the hold starts again, so MISSION_ITEM_REACHED comes a whole hold after
the last append. The mock runs as a user starts it (`python -m sitl_mock`, its own process),
a bare pymavlink ground station replays the recorded session over UDP on 127.0.0.1, and the
answers must be the recorded ones. Times compared are vehicle times (`time_boot_ms`).
"""

from __future__ import annotations

import contextlib
import json
import math
import time
from collections.abc import Callable

import pytest

from sitl_mock.raw_gcs import RawGcs
from tests.processes import REPO_ROOT, mock_and_gcs
from uavmon.mission.items import MissionItem

pytestmark = [pytest.mark.slow, pytest.mark.timeout(180)]
FIXTURE = json.loads((REPO_ROOT / "tests/fixtures/sitl/sessions/restart_on_change.json").read_text())
SESSIONS = FIXTURE["sessions"]
HOME = tuple(FIXTURE["home"])
ARM, SET_MODE, TAKEOFF = 400, 176, 22
AUTO, GUIDED = 3, 4
ACCEPTED = 0
EKF_POS_HORIZ_ABS = 0x10
RESTARTED = "Auto mission changed, restarted command"
KEPT_TEXTS = ("Mission:", "Auto mission", "Flight plan", "Reached")  # what the fixture keeps
M_PER_DEG = 111_320.0


def mock() -> contextlib.AbstractContextManager[RawGcs]:
    """`python -m sitl_mock --autopilot ardupilot` at the recording's home, 5x."""
    return mock_and_gcs("--autopilot", "ardupilot", "--home", ",".join(map(str, HOME)), "--speedup", "5",
                        "--ready-s", "2")


def item_of(row: dict) -> MissionItem:
    return MissionItem(row["seq"], row["frame"], row["command"], param1=row["param1"],
                       x=row["lat_e7"], y=row["lon_e7"], z=row["alt"])


class Session:
    """A ground station that keeps the vehicle's clock and what it said, as the probe did:
    every message read advances `t_ms` (the latest `time_boot_ms`), every STATUSTEXT and
    MISSION_ITEM_REACHED is logged with the vehicle time around it."""

    def __init__(self, gcs: RawGcs) -> None:
        self.gcs = gcs
        self.t_ms = 0
        self.events: list[dict] = []  # like the fixture's: kind, t_ms, ...
        self.position: tuple[float, float] | None = None
        self.rel_alt = 0.0
        self.acks: list[tuple[int, int]] = []
        self.requests: list[int] = []
        self.mission_acks: list[int] = []

    def pump(self, until: Callable[[], bool], wall_s: float = 60.0) -> bool:
        deadline = time.monotonic() + wall_s
        while time.monotonic() < deadline:
            if until():
                return True
            if time.monotonic() - self.gcs._last_heartbeat >= 0.5:
                self.gcs.heartbeat()
            msg = self.gcs.conn.recv_match(blocking=True, timeout=0.05)
            if msg is not None and msg.get_srcSystem() == 1:
                self._handle(msg)
        return until()

    def _handle(self, msg) -> None:
        kind = msg.get_type()
        if hasattr(msg, "time_boot_ms"):
            self.t_ms = max(self.t_ms, msg.time_boot_ms)
        if kind == "STATUSTEXT":
            self.events.append({"kind": "text", "t_ms": self.t_ms, "severity": msg.severity,
                                "text": msg.text})
        elif kind == "MISSION_ITEM_REACHED":
            self.events.append({"kind": "reached", "t_ms": self.t_ms, "seq": msg.seq,
                                "position": self.position})
        elif kind == "COMMAND_ACK":
            self.acks.append((msg.command, msg.result))
        elif kind in ("MISSION_REQUEST", "MISSION_REQUEST_INT"):
            self.requests.append(msg.seq)
        elif kind == "MISSION_ACK":
            self.mission_acks.append(msg.type)
        elif kind == "GLOBAL_POSITION_INT":
            self.position = (msg.lat / 1e7, msg.lon / 1e7)
            self.rel_alt = msg.relative_alt / 1000.0
        elif kind == "EKF_STATUS_REPORT" and msg.flags & EKF_POS_HORIZ_ABS:
            self.events.append({"kind": "ekf", "t_ms": self.t_ms})

    def mark(self, kind: str, **fields: object) -> None:
        self.events.append({"kind": kind, "t_ms": self.t_ms, **fields})

    def wait_vehicle_s(self, seconds: float) -> None:
        start = self.t_ms
        assert self.pump(lambda: self.t_ms - start >= seconds * 1000.0)

    def command(self, command: int, *params: float) -> int | None:
        n = len(self.acks)
        self.gcs.mav.command_long_send(1, 1, command, 0, *params, *([0.0] * (7 - len(params))))
        self.pump(lambda: any(c == command for c, _ in self.acks[n:]), wall_s=5.0)
        return next((r for c, r in self.acks[n:] if c == command), None)

    def _serve(self, items: dict[int, MissionItem]) -> int | None:
        n_acks, served = len(self.mission_acks), 0

        def answered() -> bool:
            nonlocal served
            while served < len(self.requests):
                seq = self.requests[served]
                served += 1
                if seq in items:
                    self.gcs.send_item(items[seq])
            return len(self.mission_acks) > n_acks
        self.pump(answered, wall_s=10.0)
        return self.mission_acks[n_acks] if len(self.mission_acks) > n_acks else None

    def upload(self, items: list[MissionItem]) -> int | None:
        self.requests.clear()
        self.gcs.mav.mission_count_send(1, 1, len(items), 0)
        return self._serve({i.seq: i for i in items})

    def write(self, item: MissionItem) -> int | None:
        """MISSION_WRITE_PARTIAL_LIST item.seq..item.seq, as uavmon appends."""
        self.requests.clear()
        self.mark("append_sent", seq=item.seq)
        self.gcs.mav.mission_write_partial_list_send(1, 1, item.seq, item.seq, 0)
        result = self._serve({item.seq: item})
        self.mark("append_acked", seq=item.seq, result=result)
        return result

    def texts_since(self, text: str) -> bool:
        return any(e["kind"] == "text" and e["text"] == text for e in self.events)

    def reached(self, seq: int) -> bool:
        return any(e["kind"] == "reached" and e["seq"] == seq for e in self.events)

    def distance_m(self, row: dict) -> float:
        if self.position is None:
            return math.inf
        lat, lon = row["lat_e7"] / 1e7, row["lon_e7"] / 1e7
        dn = (self.position[0] - lat) * M_PER_DEG
        de = (self.position[1] - lon) * M_PER_DEG * math.cos(math.radians(lat))
        return math.hypot(dn, de)

    def fly_up_in_auto(self, mission: list[dict]) -> None:
        """Upload, GUIDED, arm, NAV_TAKEOFF 10 m, AUTO: the recording's start."""
        self.gcs.mav.request_data_stream_send(1, 1, 0, 10, 1)
        assert self.pump(lambda: any(e["kind"] == "ekf" for e in self.events))
        assert self.upload([item_of(row) for row in mission]) == ACCEPTED
        assert self.command(SET_MODE, 1, GUIDED) == ACCEPTED
        assert self.command(ARM, 1) == ACCEPTED
        assert self.command(TAKEOFF, 0, 0, 0, 0, 0, 0, 10) == ACCEPTED
        assert self.pump(lambda: self.rel_alt > 9.5)
        self.events.clear()  # the fixture starts at AUTO
        self.mark("auto", result=self.command(SET_MODE, 1, AUTO))


def first(events: list[dict], kind: str, **match: object) -> dict:
    return next(e for e in events if e["kind"] == kind and all(e.get(k) == v for k, v in match.items()))


def segments(events: list[dict]) -> list[list[tuple[int, str]]]:
    """(severity, text) said after each write's MISSION_ACK, up to the next write or the
    first MISSION_ITEM_REACHED after the last one."""
    out: list[list[tuple[int, str]]] = []
    current: list[tuple[int, str]] | None = None
    for e in events:
        if e["kind"] == "append_acked":
            current = []
            out.append(current)
        elif e["kind"] in ("append_sent", "reached") or e.get("text", "").startswith("Reached"):
            current = None  # (SITL sends the REACHED first, the mock its text: either ends it)
        elif e["kind"] == "text" and current is not None and e["text"].startswith(KEPT_TEXTS):
            current.append((e["severity"], e["text"]))
    return out


def reached_seqs(events: list[dict], after_kind: str = "auto") -> list[int]:
    start = first(events, after_kind)["t_ms"]
    return [e["seq"] for e in events if e["kind"] == "reached" and e["t_ms"] >= start]


def restarts_hold_at(events: list[dict]) -> tuple[float, float] | None:
    """Vehicle time (s) from the last write that restarted the held waypoint to its
    MISSION_ITEM_REACHED, as (earliest, latest): the write's time is known to within the
    messages read around it (before sending it, after its ACK), REACHED's to one stream
    period. None if no write restarted it."""
    restarting = None
    sent_all = [e for e in events if e["kind"] == "append_sent"]
    acked_all = [e for e in events if e["kind"] == "append_acked"]
    for sent, acked, seg in zip(sent_all, acked_all, segments(events), strict=True):
        if (2, RESTARTED) in seg:
            restarting = (sent["t_ms"], acked["t_ms"])
    if restarting is None:
        return None
    reached_ms = first(events, "reached", seq=2)["t_ms"]
    return (reached_ms - restarting[1]) / 1000.0 - 0.2, (reached_ms - restarting[0]) / 1000.0 + 0.2


def assert_same_answers(events: list[dict], fixture: list[dict]) -> None:
    """The texts after each write, the REACHED order and the hold after the last restart
    are the recorded ones."""
    assert segments(events) == segments(fixture), (segments(events), segments(fixture))
    assert reached_seqs(events) == reached_seqs(fixture)
    window, recorded = restarts_hold_at(events), restarts_hold_at(fixture)
    assert (window is None) == (recorded is None), (window, recorded)
    if window is not None and recorded is not None:
        expected = sum(recorded) / 2.0  # the recording's own bracket is exact (same t_ms)
        assert window[1] - window[0] < 4.0, window  # precise enough to tell 20 s from 15 s
        assert window[0] <= expected <= window[1], (window, expected)


def test_appends_restart_the_waypoint_en_route_and_its_hold_as_on_the_firmware() -> None:
    recorded = SESSIONS["append_en_route_and_while_holding"]
    fixture = recorded["events"]
    wp = recorded["mission"][2]
    appends = [item_of(row) for row in recorded["appends"]]
    # the recording's own timing, in vehicle time
    sent = [e["t_ms"] for e in fixture if e["kind"] == "append_sent"]
    en_route_s = (sent[0] - first(fixture, "text", text="Mission: 2 WP")["t_ms"]) / 1000.0
    into_hold_s = (sent[1] - first(fixture, "at_A")["t_ms"]) / 1000.0
    apart_s = (sent[2] - sent[1]) / 1000.0
    hold_after_append_s = (first(fixture, "reached", seq=2)["t_ms"] - sent[2]) / 1000.0
    assert (en_route_s, into_hold_s, apart_s, hold_after_append_s) == (3.0, 8.0, 5.0, 20.0)

    with mock() as gcs:
        s = Session(gcs)
        s.fly_up_in_auto(recorded["mission"])
        assert s.pump(lambda: s.texts_since("Mission: 2 WP"))
        s.wait_vehicle_s(en_route_s)
        assert s.distance_m(wp) > 10.0  # still on the way
        assert s.write(appends[0]) == ACCEPTED
        assert s.pump(lambda: s.distance_m(wp) < 1.0 or s.reached(2))
        assert not s.reached(2), "the restart skipped the waypoint it was flying to"
        s.mark("at_A")
        s.wait_vehicle_s(into_hold_s)
        assert s.write(appends[1]) == ACCEPTED
        s.wait_vehicle_s(apart_s)
        assert s.write(appends[2]) == ACCEPTED
        assert s.pump(lambda: s.reached(5), wall_s=90.0)
        events = s.events

    assert_same_answers(events, fixture)
    assert all(seg[-1] == (2, RESTARTED) for seg in segments(events))
    assert reached_seqs(events) == [1, 2, 3, 4, 5]
    assert s.distance_m(wp) > 80.0  # it flew on, to WP 5 (90 m further)
    lat, lon = first(events, "reached", seq=2)["position"]
    assert math.hypot((lat - wp["lat_e7"] / 1e7) * M_PER_DEG, (lon - wp["lon_e7"] / 1e7) * M_PER_DEG) < 3.0


def test_every_write_restarts_the_hold_also_beyond_three_commands_and_unchanged_items() -> None:
    # The source compares the next three nav commands; SITL restarted the hold for an append
    # five commands ahead and for items rewritten unchanged (the comparison is bytewise).
    recorded = SESSIONS["writes_outside_the_window"]
    fixture = recorded["events"]
    wp = recorded["mission"][2]
    writes = [item_of(row) for row in recorded["appends"]]
    sent = [e["t_ms"] for e in fixture if e["kind"] == "append_sent"]
    gaps_s = [(sent[0] - first(fixture, "at_A")["t_ms"]) / 1000.0,
              (sent[1] - sent[0]) / 1000.0, (sent[2] - sent[1]) / 1000.0]
    assert gaps_s == [5.0, 5.0, 5.0]
    with mock() as gcs:
        s = Session(gcs)
        s.fly_up_in_auto(recorded["mission"])
        assert s.pump(lambda: s.distance_m(wp) < 1.0 or s.reached(2))
        assert not s.reached(2)
        s.mark("at_A")
        for gap_s, write in zip(gaps_s, writes, strict=True):
            s.wait_vehicle_s(gap_s)
            assert s.write(write) == ACCEPTED
        assert s.pump(lambda: s.reached(2), wall_s=90.0)
        events = s.events
    assert_same_answers(events, fixture)
    assert [seg[-1] for seg in segments(events)] == [(2, RESTARTED)] * 3


def test_no_restart_in_an_auto_takeoff_and_a_full_upload_restarts_with_the_new_item() -> None:
    recorded = SESSIONS["takeoff_submode_and_full_reupload"]
    fixture = recorded["events"]
    mission = [item_of(row) for row in recorded["mission"]]
    appended = item_of(recorded["appends"][0])
    moved = recorded["reupload_wp2"]
    takeoff_ms = first(fixture, "text", text="Mission: 1 Takeoff")["t_ms"]
    climb_s = round((first(fixture, "append_sent")["t_ms"] - takeoff_ms) / 1000.0, 1)
    wp_ms = first(fixture, "text", text="Mission: 2 WP")["t_ms"]
    en_route_s = round((first(fixture, "dist_to_A_before_reupload")["t_ms"] - wp_ms) / 1000.0, 1)
    assert (climb_s, en_route_s) == (2.0, 3.0)

    def said(events: list[dict], start: str, end: str) -> list[str]:
        """Texts from the first event of kind `start` to the first of kind `end` after it."""
        a = events.index(first(events, start))
        b = next(i for i, e in enumerate(events)
                 if i > a and (e["kind"] == end or e.get("text", "").startswith("Reached")))
        return [e["text"] for e in events[a:b] if e["kind"] == "text"]

    with mock() as gcs:
        s = Session(gcs)
        s.fly_up_in_auto(recorded["mission"])
        assert s.pump(lambda: s.texts_since("Mission: 1 Takeoff"))
        s.wait_vehicle_s(climb_s)
        assert s.rel_alt < 25.0  # still climbing to 30 m
        assert s.write(appended) == ACCEPTED
        assert s.pump(lambda: s.reached(1))
        assert s.pump(lambda: s.texts_since("Mission: 2 WP"))
        s.wait_vehicle_s(en_route_s)
        moved_mission = [*mission[:2], item_of(moved), mission[3], appended]
        s.mark("reupload_sent")
        assert s.upload(moved_mission) == ACCEPTED
        s.mark("reupload")
        assert s.pump(lambda: s.reached(2), wall_s=90.0)
        s.mark("at_reached_2", to_A2=round(s.distance_m(moved), 1))
        events = s.events
    # appended during the AUTO takeoff: nothing restarts, nothing is said (SITL and mock)
    for log in (fixture, events):
        assert not any(t.startswith("Auto mission") for t in said(log, "append_sent", "reached")), log
    # the whole list again while flying to WP 2: it restarts WP 2 as uploaded (moved east);
    # SITL says so as items are written and once after the ACK, the mock once
    assert RESTARTED in said(fixture, "dist_to_A_before_reupload", "reached")
    assert said(events, "reupload_sent", "reached")[-2:] == ["Mission: 2 WP", RESTARTED]
    assert first(fixture, "at_reached_2")["to_A2"] < 3.0 and first(events, "at_reached_2")["to_A2"] < 3.0
    assert reached_seqs(events) == reached_seqs(fixture) == [1, 2]
