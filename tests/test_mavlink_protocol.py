"""The mission protocol's awkward cases, against a scripted vehicle side over real UDP:
legacy requests, NACK-then-continue, duplicates, loss, a lost final ACK, a refused item,
the retry budget, and what a failed upload leaves on board for each flavour."""

from __future__ import annotations

import pytest
from scripted_vehicle import ScriptedVehicle

from uavmon.mavlink import CommandRejected, CommandSettings, LinkTimeout, MissionTransferFailed, Vehicle
from uavmon.mavlink.link import Link
from uavmon.mavlink.mission_protocol import TransferSettings
from uavmon.mavlink.mission_transfers import list_difference
from uavmon.mavlink.wire import mavlink
from uavmon.mission.items import CMD_NAV_WAYPOINT, FRAME_GLOBAL, MissionItem, encode_deg

pytestmark = pytest.mark.timeout(30)
ARDUPILOT = mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA
PX4 = mavlink.MAV_AUTOPILOT_PX4
FAST = TransferSettings(item_timeout_s=0.1, retries=5)


def waypoints(n: int, lat: float = 0.01) -> list[MissionItem]:
    return [MissionItem(i, 6, CMD_NAV_WAYPOINT, param1=5.0, x=encode_deg(lat + 0.001 * i),
                        y=encode_deg(37.05), z=60.0) for i in range(n)]


HOME = MissionItem(0, FRAME_GLOBAL, CMD_NAV_WAYPOINT, x=encode_deg(0.0), y=encode_deg(37.0), z=1900.0)


class Once:
    """A fault that happens the first time (event, seq) is seen, and never again."""

    def __init__(self, **wanted: str) -> None:
        self.wanted = {(k.split("_")[0], int(k.split("_")[1])): v for k, v in wanted.items()}
        self.spent: set = set()

    def __call__(self, event: str, seq: int) -> str | None:
        key = (event, seq)
        if key in self.wanted and key not in self.spent:
            self.spent.add(key)
            return self.wanted[key]
        return None


@pytest.fixture
def rig():
    made = []

    def make(autopilot: int = ARDUPILOT, mission=None, faults=None):
        link = Link.open("udpin:127.0.0.1:0")
        peer = ScriptedVehicle(link.local_address[1], autopilot=autopilot, mission=mission,
                               faults=faults)
        made.append((link, peer))
        link.wait_vehicle(5)
        return Vehicle(link, transfer=FAST), peer

    yield make
    for link, peer in made:
        link.close()
        peer.close()


def same(a, b) -> bool:
    return list_difference(a, b) is None


def test_legacy_requests_nack_then_continue_and_duplicates(rig):
    faults = Once(item_2="nack_then_rerequest", request_3="duplicate")
    vehicle, peer = rig(ARDUPILOT, faults=faults)
    items = waypoints(5)
    vehicle.upload_mission(items, home=HOME)
    assert peer.completed_uploads == 1
    assert same(peer.mission[1:], items)  # what the vehicle stored, after its home item
    assert same(peer.mission[:1], [HOME])
    seqs = [seq for seq, _ in peer.received_items]
    assert seqs.count(2) == 2 and seqs.count(3) == 2  # re-requested, and asked for twice


def test_a_lost_item_is_resent_after_the_timeout(rig):
    vehicle, peer = rig(PX4, faults=Once(item_1="drop"))
    items = waypoints(3)
    vehicle.upload_mission(items)
    assert same(peer.mission, items)
    assert [seq for seq, _ in peer.received_items].count(1) == 2


def test_a_lost_final_ack_is_settled_by_reading_back(rig):
    vehicle, peer = rig(PX4, faults=Once(ack_4="lose"))
    items = waypoints(4)
    vehicle.upload_mission(items)  # no error: the read-back shows the mission arrived
    assert peer.completed_uploads == 1 and same(peer.mission, items)


def test_a_refused_item_on_ardupilot_restores_the_previous_mission(rig):
    previous = waypoints(3, lat=0.05)
    vehicle, peer = rig(ARDUPILOT, mission=[HOME, *previous], faults=Once(item_3="refuse"))
    with pytest.raises(MissionTransferFailed) as err:
        vehicle.upload_mission(waypoints(5))
    failure = err.value
    assert failure.seq == 2 and failure.result == "MAV_MISSION_UNSUPPORTED_FRAME"
    assert "refused item 2 with MAV_MISSION_UNSUPPORTED_FRAME" in str(failure)
    assert "previous mission (3 items) was restored" in failure.vehicle_state
    assert same(peer.mission[1:], previous)
    assert vehicle.download_mission().items == vehicle.missions.known()


def test_a_failed_upload_on_px4_leaves_the_previous_mission(rig):
    previous = waypoints(2, lat=0.05)
    vehicle, peer = rig(PX4, mission=previous, faults=lambda event, seq: "drop"
                        if (event, seq) == ("item", 1) else None)
    with pytest.raises(MissionTransferFailed) as err:
        vehicle.upload_mission(waypoints(4))
    failure = err.value
    assert failure.stage == "item" and failure.retries == 5
    assert "no request for item 2 after item 1 was sent 6 times" in str(failure)
    assert "kept its previous mission (PX4 applies an upload only once it is complete)" in str(failure)
    assert same(peer.mission, previous)


def test_empty_upload_and_download_strip_ardupilots_home(rig):
    vehicle, peer = rig(ARDUPILOT, mission=[HOME, *waypoints(2)])
    back = vehicle.download_mission()
    assert same(back.items, waypoints(2)) and [i.seq for i in back.items] == [0, 1]
    assert same([back.home], [HOME])
    vehicle.upload_mission([])  # ArduPilot still gets its home item: count 1
    assert peer.completed_uploads == 1 and len(peer.mission) == 1
    assert vehicle.download_mission().items == []


def test_commands_are_resent_with_the_confirmation_counted_and_wait_through_in_progress(rig):
    def replies(msg):
        if msg.command != mavlink.MAV_CMD_DO_SET_HOME:
            return [mavlink.MAV_RESULT_ACCEPTED]
        if msg.confirmation == 0:
            return []  # the first send is "lost"
        return [mavlink.MAV_RESULT_IN_PROGRESS, mavlink.MAV_RESULT_IN_PROGRESS,
                mavlink.MAV_RESULT_ACCEPTED]

    vehicle, peer = rig(PX4)
    peer.command_replies = replies
    vehicle.commands.settings = CommandSettings(timeout_s=0.2, retries=5)
    ack = vehicle.commands.long(mavlink.MAV_CMD_DO_SET_HOME, [1.0])
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED
    sent = [conf for cmd, conf in peer.commands_seen if cmd == mavlink.MAV_CMD_DO_SET_HOME]
    assert sent == [0, 1]  # resent once, confirmation incremented; IN_PROGRESS stopped resends


def test_a_refused_command_says_why_and_a_silent_one_times_out(rig):
    vehicle, peer = rig(ARDUPILOT)
    peer.say = "PreArm: Need 3D Fix"
    peer.command_replies = lambda msg: ([mavlink.MAV_RESULT_FAILED]
                                        if msg.command == mavlink.MAV_CMD_COMPONENT_ARM_DISARM else [])
    with pytest.raises(CommandRejected) as err:
        vehicle.commands.long(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, [1.0])
    assert err.value.result == "MAV_RESULT_FAILED" and err.value.reason == "PreArm: Need 3D Fix"
    assert str(err.value) == ("MAV_CMD_COMPONENT_ARM_DISARM rejected by the vehicle: "
                              "MAV_RESULT_FAILED (PreArm: Need 3D Fix)")
    vehicle.commands.settings = CommandSettings(timeout_s=0.05, retries=2)
    with pytest.raises(LinkTimeout, match=r"no COMMAND_ACK for MAV_CMD_DO_SET_HOME after 3 sends"):
        vehicle.commands.long(mavlink.MAV_CMD_DO_SET_HOME, [1.0])
