"""The mock answers recorded ArduPilot SITL sessions as the firmware did (no SITL needed).

Each transcript under tests/fixtures/sitl/ (recorded by tools/record_sitl.py) is replayed
against the real mock process; every step's answer is compared with the firmware's. Where
the mock is known to differ, KNOWN_DIVERGENCES names the step and why, and is checked
strictly both ways: an unlisted divergence fails (the mock's answers changed, or a new
recording shows something new), and a listed one that no longer diverges fails too, so
whoever fixes the mock deletes exactly those entries.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from sitl_mock.conformance import (
    Session,
    differences,
    read_transcript,
    replay,
    replay_on_mock,
    start_mock,
    stop_mock,
)

pytestmark = pytest.mark.timeout(240)
FIXTURES = Path(__file__).resolve().parent / "fixtures" / "sitl"
TRANSCRIPTS = sorted(FIXTURES.glob("*.json"))

# Reasons, shared by the steps they explain; the branch expected to fix each is named.
HOME_FIX = ("home (seq 0) is the firmware's own position at boot (1800.09 m AMSL; ArduPlane's a few 1e-7 deg "
            "off), the mock reports its --home exactly (mockfw, or the storage model treating home as state)")
EMPTY_COUNT = ("an empty list (after MISSION_COUNT 0 or CLEAR_ALL) is MISSION_COUNT 0 on the firmware, "
               "home not counted though item 0 still reads back; the mock counts home, 1 (mockfw)")
BEYOND_COUNT = ("a request past the end: ArduPilot answers INVALID_SEQUENCE (MISSION_REQUEST_INT after a "
                "MISSION_COUNT, legacy MISSION_REQUEST without), the mock MISSION_COUNT + ERROR to both "
                "(mockfw)")
TIMEOUT_FLOOR = ("the mock's upload timeout is at least 3 wall seconds (sitl_mock/clock.py, for loaded "
                 "machines), the firmware's 8 vehicle s: at x10 the firmware cancels within the 12 s window, "
                 "the mock only in the next one (deliberate)")
TRUNCATING = ("ArduPilot writes an upload in place: the timed-out upload of 3 leaves 3 items; the mock "
              "keeps the previous 4 until an upload completes (its --truncating-upload does as the firmware; "
              "mockfw)")
BOOT_GUIDED = ("right after boot (arming refused, \"System not initialised\") the firmware still switches to "
               "GUIDED; the mock stays in STABILIZE until its boot stage is over (mockfw: boot). Seen since "
               "the replay gives the mock the firmware's boot timeline (sitl_mock/conformance.py "
               "FIRMWARE_BOOT); before, the mock's 0.6 s boot was over by then, or not, by timing")
PLANE_ARM_TEXTS = ("ArduPlane announces \"Mission: 1 Takeoff\" when AUTO is set disarmed and says "
                   "\"Armed AUTO, xaccel = ..., waiting 0.2 sec\" first when armed in AUTO; the mock says "
                   "the takeoff at arming only (mockfw, recorded 2026-12-24, not fixed yet)")
PLANE_LAND = ("ArduPlane reports MISSION_ITEM_REACHED up to the last waypoint (4), not for NAV_LAND, and its "
              "texts include the landing approach and glide slope; the mock reports the land item (5) "
              "reached too (mockfw, recorded 2026-12-24, not fixed yet)")
AUTO_TEXT = "AUTO says \"Mission: 1 Takeoff\" on the firmware, nothing on the mock (mockfw)"
PROGRESS = ("the firmware reports MISSION_ITEM_REACHED for the final RTL (4) at touchdown and "
            "MISSION_CURRENT 0 after disarming, with \"Mission: N WP\" / \"Reached command #N\" texts; "
            "the mock stops at current 4, reached 3, and says \"Mission complete, disarming\" "
            "(mockfw: mission progress)")

MISSION_FILES = {"mdp_zebra_4x4.plan": 53, "mdp_zebra_4x4.waypoints": 53, "tsp_4x4_nanyuki.geojson": 21,
                 "tsp_4x4_nanyuki.kml": 21, "tsp_4x4_nanyuki.plan": 21, "tsp_4x4_nanyuki.waypoints": 21}


def _missions(vehicle: str) -> dict[str, str]:
    """Each missions/ file: home, takeoff (NaN yaw), DO_CHANGE_SPEED, waypoints, RTL."""
    out = {}
    for name in MISSION_FILES:
        get = f"{vehicle}-missions:{name}/download/get"
        out |= {f"{get} 0": HOME_FIX}
    return out


def _edges(vehicle: str) -> dict[str, str]:
    e = f"{vehicle}-edges:"
    out = {e + "beyond/request int": BEYOND_COUNT, e + "beyond/request": BEYOND_COUNT,
           e + "timeout/item 0": TIMEOUT_FLOOR, e + "timeout/settle": TIMEOUT_FLOOR,
           e + "timeout/download/list": TRUNCATING, e + "timeout/download/get 3": TRUNCATING}
    parts = ("loiter", "empty", "order", "clear", "partial", "cancel", "timeout")
    out |= {e + f"{part}/download/get 0": HOME_FIX for part in parts}
    if vehicle == "copter":  # ArduPlane re-saves home while disarmed: its count is 0 or 1 ("either")
        out[e + "empty/download/list"] = out[e + "clear/download/list"] = EMPTY_COUNT
    return out


KNOWN_DIVERGENCES: dict[str, str] = {
    **_missions("copter"), **_missions("plane"), **_edges("copter"), **_edges("plane"),
    "copter-flow:boot/guided": BOOT_GUIDED,
    "copter-flow:flow/download/get 0": HOME_FIX,
    "copter-flow:takeoff/auto": AUTO_TEXT,
    "copter-flow:mission/to the end": PROGRESS,
    "plane-flow:flow/download/get 0": HOME_FIX,
    "plane-flow:flight/auto disarmed": PLANE_ARM_TEXTS,
    "plane-flow:flight/arm in auto": PLANE_ARM_TEXTS,
    "plane-flow:flight/to the end": PLANE_LAND,
}


def _session_entries(session: str) -> dict[str, str]:
    prefix = f"{session}:"
    return {key[len(prefix):]: reason for key, reason in KNOWN_DIVERGENCES.items() if key.startswith(prefix)}


def test_there_are_recordings_of_both_vehicles():
    sessions = {read_transcript(path)["session"] for path in TRANSCRIPTS}
    assert {"copter-missions", "copter-flow", "copter-edges"} <= sessions, sessions
    assert {"plane-missions", "plane-flow", "plane-edges"} <= sessions, sessions


def test_every_known_divergence_names_a_recorded_step():
    steps = {f"{t['session']}:{s['id']}" for t in map(read_transcript, TRANSCRIPTS) for s in t["steps"]}
    assert not sorted(set(KNOWN_DIVERGENCES) - steps)


def _marks(path: Path) -> list:
    """The flight and the edge cases take 20 s of wall time each (their windows): slow tier."""
    return [pytest.mark.slow] if path.stem.endswith(("-flow", "-edges")) else []


@pytest.mark.parametrize("path", [pytest.param(p, id=p.stem, marks=_marks(p)) for p in TRANSCRIPTS])
@pytest.mark.slow
def test_the_mock_answers_as_the_firmware_did(path, tmp_path):
    transcript = read_transcript(path)
    known = _session_entries(transcript["session"])
    results = replay_on_mock(transcript, cwd=tmp_path)
    assert [r.id for r in results] == [s["id"] for s in transcript["steps"]]
    diverging = {r.id: r.differences for r in results if r.differences}
    unlisted = [(step, diffs) for step, diffs in diverging.items() if step not in known]
    stopped = [step for step in known if step not in diverging]
    problems = []
    if unlisted:
        step, diffs = unlisted[0]
        problems.append(f"{len(unlisted)} unlisted divergence(s); the first, {transcript['session']}:{step}: "
                        + "; ".join(diffs))
    if stopped:
        problems.append("no longer diverging, delete from KNOWN_DIVERGENCES: "
                        + ", ".join(f"{transcript['session']}:{s}" for s in stopped))
    assert not problems, "\n".join(problems)


def test_a_different_vehicle_is_told_apart(tmp_path):
    """The comparison can fail: ArduCopter's plain upload, which the ArduPilot mock answers as
    the firmware did, replayed against the PX4 mock differs at its first step (PX4 asks with
    MISSION_REQUEST_INT, ArduPilot with the legacy MISSION_REQUEST)."""
    transcript = read_transcript(FIXTURES / "copter-edges.json")
    transcript["steps"] = [s for s in transcript["steps"] if s["id"].startswith("loiter/upload/")]
    assert "copter-edges:loiter/upload/count" not in KNOWN_DIVERGENCES
    mock, connection = start_mock("px4", transcript["speedup"], "0.29,36.90,1800", tmp_path)
    try:
        session = Session.open(connection, transcript["speedup"], heartbeat_timeout_s=20.0)
        try:
            results = replay(transcript, session)
        finally:
            session.close()
    finally:
        stop_mock(mock)
    first = next(r for r in results if r.differences)
    assert first.id == "loiter/upload/count", first
    assert first.differences[0] == ("answer.messages[0].type: firmware 'MISSION_REQUEST', "
                                    "here 'MISSION_REQUEST_INT'"), first.differences


def test_home_may_wander_a_few_1e7_degrees_and_nothing_else_may():
    """ArduPilot's item 0 is its GPS fix, which moves by a few 1e-7° between runs of the same
    firmware; every other field, and every other item, must match exactly."""
    home = {"type": "MISSION_ITEM_INT", "seq": 0, "x": 2900000, "y": 369000000, "z": 1800.09,
            "mission_type": 0}
    assert differences({"messages": [home]}, {"messages": [dict(home, x=2899998, y=369000001)]}) == []
    assert differences({"messages": [home]}, {"messages": [dict(home, x=2899980)]}) == [
        "answer.messages[0].x: firmware 2900000, here 2899980"]
    assert differences({"messages": [home]}, {"messages": [dict(home, z=1801.0)]})
    item = dict(home, seq=1)
    assert differences({"messages": [item]}, {"messages": [dict(item, x=2900001)]})
    fence = dict(home, mission_type=1)
    assert differences({"messages": [fence]}, {"messages": [dict(fence, y=369000001)]})
