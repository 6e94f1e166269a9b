"""The firmware storage model against what the firmware stored, and verification with it.

`tests/fixtures/storage/*.json` were recorded on ArduPilot SITL by `tools/measure_storage.py`
(one item uploaded, downloaded back): `stored_form(sent)` must be exactly what came back, so
a change of the model that the firmware does not share fails here. The mock stores with the
same model: uploading the recorded items to it must give back the same, and refuse the same.
uavmon's own mission files upload with verification on to the mock of both flavours, and the
ArduPilot mock gives back what ArduCopter SITL gave back for them (`arducopter-downloads/`:
`uavmon mission upload FILE --connect tcp:127.0.0.1:5770` with verification on, then
`uavmon mission download`, against `arducopter -w --home 0.29,36.90,1800,0`).
"""

from __future__ import annotations

import json
import math
from dataclasses import fields, replace
from pathlib import Path

import pytest
from mission_samples import area_4x4

from sitl_mock import MockVehicle
from sitl_mock.raw_gcs import RawGcs
from uavmon.fly.items import FlightItems
from uavmon.mavlink import MissionTransferFailed, Vehicle
from uavmon.mavlink.codec import item_from_message, item_message
from uavmon.mavlink.flavour import flavour_for
from uavmon.mavlink.mission_transfers import item_difference, list_difference
from uavmon.mavlink.storage import StorageKind, f32, kind_for, stored_form
from uavmon.mavlink.wire import mavlink
from uavmon.mission.files import read_mission
from uavmon.mission.items import MissionItem

pytestmark = pytest.mark.timeout(120)
REPO_ROOT = Path(__file__).resolve().parents[1]
FIXTURES = REPO_ROOT / "tests" / "fixtures" / "storage"
MISSION_FILES = sorted(p for p in (REPO_ROOT / "missions").iterdir()
                       if p.suffix in (".waypoints", ".plan"))
_FLOATS = {"NaN": math.nan, "Infinity": math.inf, "-Infinity": -math.inf}


def _item(record: dict) -> MissionItem:
    return MissionItem(**{f.name: _FLOATS.get(record[f.name], record[f.name])
                          for f in fields(MissionItem)})


def _fixture(name: str) -> dict:
    path = FIXTURES / f"{name}.json"
    assert path.exists(), f"{path.name} missing: record it with tools/measure_storage.py on {name} SITL"
    return json.loads(path.read_text(encoding="utf-8"))


def _pairs(name: str) -> list[tuple[StorageKind, MissionItem, MissionItem]]:
    doc = _fixture(name)
    kind = kind_for(doc["autopilot"], doc["mav_type"])
    return [(kind, _item(p["sent"]), _item(p["stored"])) for p in doc["pairs"]]


@pytest.mark.parametrize(("name", "kind"), [("arducopter", StorageKind.ARDUCOPTER),
                                            ("arduplane", StorageKind.ARDUPLANE)])
def test_the_recorded_vehicle_is_the_kind_it_is_named_for(name, kind):
    doc = _fixture(name)
    assert kind_for(doc["autopilot"], doc["mav_type"]) is kind
    assert len(doc["pairs"]) >= 30, "every command uavmon uses, several ways each"


@pytest.mark.parametrize("name", ["arducopter", "arduplane"])
def test_stored_form_is_what_the_firmware_stored(name):
    wrong = []
    for kind, sent, stored in _pairs(name):
        modelled = stored_form(sent, kind)
        if modelled != stored:
            wrong.append(f"command {sent.command} frame {sent.frame} {sent.params}: model "
                         f"{modelled}, firmware {stored}")
    assert not wrong, "\n".join(wrong)


@pytest.mark.parametrize("name", ["arducopter", "arduplane"])
def test_verification_accepts_every_recorded_read_back_and_catches_a_kept_field(name):
    pairs = _pairs(name)
    flavour = flavour_for(mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, _fixture(name)["mav_type"])
    for _kind, sent, stored in pairs:
        assert item_difference(sent, stored, flavour) is None, (sent, stored)
    # Whatever the firmware keeps must still match: a stored location one 1e-7 degree off,
    # or an altitude one centimetre off, is a difference.
    _kind, sent, stored = pairs[0]
    assert item_difference(sent, replace(stored, x=stored.x + 1), flavour) is not None
    assert item_difference(sent, replace(stored, z=stored.z + 0.01), flavour) is not None


def test_copter_verification_names_the_dropped_field_only_when_it_was_kept():
    flavour = flavour_for(mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, mavlink.MAV_TYPE_QUADROTOR)
    sent = MissionItem(1, 6, 16, 5.0, 2.0, 0.0, math.nan, x=2905000, y=369005000, z=20.0)
    as_stored = MissionItem(1, 3, 16, 5.0, x=2905000, y=369005000, z=20.0)
    assert item_difference(sent, as_stored, flavour) is None
    assert item_difference(sent, replace(as_stored, param1=4.0), flavour) == \
        "param1: sent 5.0, vehicle has 4.0"
    # Without the model (a generic vehicle) the same read-back is a difference.
    assert item_difference(sent, as_stored, flavour_for(0)) is not None


@pytest.fixture
def ardupilot_mock():
    mock = MockVehicle(links=["udpin:127.0.0.1:0"], autopilot="ardupilot", speedup=50.0,
                       prearm_s=0.5).start()
    yield mock
    mock.stop()


def _probe(mock: MockVehicle, items: list[MissionItem]) -> tuple[int, list[MissionItem]]:
    """Upload [home, *items] with bare pymavlink (no uavmon transfer code), download back."""
    gcs = RawGcs(mock.port())
    try:
        result = gcs.upload([MissionItem(0, 0, 16), *items])
        got = gcs.download() if result == mavlink.MAV_MISSION_ACCEPTED else []
    finally:
        gcs.close()
    assert got is not None, "the mock did not answer the download"
    return result, [item_from_message(msg) for msg in got[1:]]


def test_the_ardupilot_mock_stores_what_arducopter_stored(ardupilot_mock):
    pairs = _pairs("arducopter")
    result, got = _probe(ardupilot_mock, [replace(sent, seq=i + 1) for i, (_, sent, _) in
                                          enumerate(pairs)])
    assert result == mavlink.MAV_MISSION_ACCEPTED
    expected = [replace(stored, seq=i + 1) for i, (_, _, stored) in enumerate(pairs)]
    assert [replace(g, current=0) for g in got] == expected


def test_the_ardupilot_mock_refuses_what_arducopter_refused(ardupilot_mock):
    doc = _fixture("arducopter")
    for refusal in doc["refused"]:
        sent = _item(refusal["sent"])
        result, _ = _probe(ardupilot_mock, [sent])
        assert mavlink.enums["MAV_MISSION_RESULT"][result].name == refusal["result"], sent


def test_codec_decodes_both_messages_the_same_way():
    """MISSION_ITEM_INT exactly; legacy MISSION_ITEM's float32 degrees to the nearest 1e-7
    degree they hold; x/y of a command without a location are plain numbers in both."""
    located = MissionItem(3, 6, 16, 1.5, x=-2905001, y=1799999999, z=12.5)
    plain = MissionItem(4, 0, 177, 2.0, 3.0, x=7, y=-9)
    wire = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)

    def round_trip(item: MissionItem, legacy: bool) -> MissionItem:
        packed = item_message(item, 1, 1, legacy=legacy).pack(wire)
        return item_from_message(wire.decode(bytearray(packed)))

    for item in (located, plain):
        assert round_trip(item, legacy=False) == item
    as_float = replace(located, x=round(f32(located.x / 1e7) * 1e7), y=round(f32(located.y / 1e7) * 1e7))
    assert round_trip(located, legacy=True) == as_float and as_float.y == 1800000000
    assert round_trip(plain, legacy=True) == plain


def test_a_mission_file_verifies_against_what_arducopter_gave_back_and_the_mock_agrees():
    """missions/tsp_4x4_nanyuki.waypoints as uploaded to ArduCopter SITL and downloaded back
    (recorded in /work/shared/sitl, copied to the fixtures): verification passes, and the
    ArduPilot mock gives back the same items."""
    sent = read_mission(REPO_ROOT / "missions" / "tsp_4x4_nanyuki.waypoints").items
    firmware = read_mission(FIXTURES / "tsp_4x4_nanyuki.as-arducopter-stores.waypoints").items
    copter = flavour_for(mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, mavlink.MAV_TYPE_QUADROTOR)
    assert list_difference(sent, firmware, copter) is None
    mock = MockVehicle(links=["udpin:127.0.0.1:0"], autopilot="ardupilot", speedup=50.0,
                       prearm_s=0.5).start()
    try:
        with Vehicle.connect(f"udpout:127.0.0.1:{mock.port()}", timeout_s=10) as vehicle:
            vehicle.upload_mission(sent, verify=True)
            assert vehicle.download_mission().items == list(firmware)
    finally:
        mock.stop()


@pytest.mark.parametrize("flavour", ["ardupilot", "px4"])
@pytest.mark.parametrize("path", MISSION_FILES, ids=lambda p: p.name)
def test_uavmons_own_mission_files_verify_against_the_mock(flavour, path):
    mission = read_mission(path)
    mock = MockVehicle(links=["udpin:127.0.0.1:0"], autopilot=flavour, speedup=50.0,
                       prearm_s=0.5).start()
    try:
        with Vehicle.connect(f"udpout:127.0.0.1:{mock.port()}", timeout_s=10) as vehicle:
            try:
                vehicle.upload_mission(mission.items, verify=True)
            except MissionTransferFailed as failure:
                pytest.fail(f"{path.name} on the {flavour} mock: {failure}")
            got = vehicle.download_mission().items
    finally:
        mock.stop()
    assert len(got) == len(mission.items)
    if flavour == "ardupilot":  # what ArduCopter SITL gave back for the same file
        recorded = read_mission(FIXTURES / "arducopter-downloads" / f"{path.name}.waypoints")
        assert got == list(recorded.items)


@pytest.mark.parametrize("kind", list(StorageKind))
def test_flight_items_carry_only_what_the_target_keeps(kind):
    area = area_4x4(side_m=4000.0)
    items = FlightItems(area, alt_m=100.0, accept_radius_m=2.0, storage=kind)
    lat, lon = area.centre_latlon(0)
    flown = [items.takeoff(lat, lon), items.speed(8.0), items.waypoint(5, 30.0)]
    for item in flown:
        assert stored_form(item, kind) == item, item  # nothing the vehicle would drop
    takeoff, _speed, waypoint = flown
    assert takeoff.param2 == 0.0  # MAVLink's NAV_TAKEOFF param2 is empty, whatever the flavour
    plane, copter = kind is StorageKind.ARDUPLANE, kind is StorageKind.ARDUCOPTER
    assert waypoint.param1 == (0.0 if plane else 30.0)  # ArduPlane stores no hold
    assert waypoint.param2 == (0.0 if copter else 2.0)  # ArduCopter stores no radius


def test_the_ardupilot_mock_takes_a_partial_write_of_a_jump_to_an_item_on_board(ardupilot_mock):
    """ArduPilot refuses a DO_JUMP whose target is neither on board nor in the upload: in a
    partial write, a target among the items kept is fine (MissionItemProtocol_Waypoints)."""
    here = MissionItem(0, 3, 16, x=2905000, y=369005000, z=20.0)
    gcs = RawGcs(ardupilot_mock.port())
    try:
        assert gcs.upload([replace(here, seq=n) for n in range(4)]) == mavlink.MAV_MISSION_ACCEPTED
        for target, result in ((3, mavlink.MAV_MISSION_ACCEPTED), (4, mavlink.MAV_MISSION_ERROR)):
            gcs.mav.mission_write_partial_list_send(1, 1, 1, 1, 0)
            assert gcs.wait("MISSION_REQUEST", where=lambda m: m.seq == 1) is not None
            gcs.send_item(MissionItem(1, 2, mavlink.MAV_CMD_DO_JUMP, float(target), 1.0))
            ack = gcs.wait("MISSION_ACK")
            assert ack is not None and ack.type == result, target
    finally:
        gcs.close()
