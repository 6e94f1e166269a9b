"""MAVSDK (native v4 binding) flies the mock as a ground station would, for both flavours."""

from __future__ import annotations

import time

import pytest
from mavsdk import ComponentType, Configuration, Mavsdk
from mavsdk.plugins.action import Action
from mavsdk.plugins.mission_raw import MissionItem, MissionRaw

from sitl_mock import MockVehicle, free_udp_port

FIELDS = ("seq", "frame", "command", "autocontinue", "param1", "param2", "param3", "param4",
          "x", "y", "z", "mission_type")


def mission_for(flavour: str, home: tuple[float, float, float], count: int = 20) -> list[MissionItem]:
    """ArduPilot: home at seq 0 and plain frames (what it stores); PX4: no home, INT frame."""
    lat0, lon0 = round(home[0] * 1e7), round(home[1] * 1e7)
    items: list[MissionItem] = []
    frame = 3 if flavour == "ardupilot" else 6
    if flavour == "ardupilot":
        items.append(MissionItem(0, 0, 16, 1, 1, 0.0, 0.0, 0.0, 0.0, lat0, lon0, float(home[2]), 0))
    items.append(MissionItem(len(items), frame, 22, 1 if flavour == "px4" else 0, 1, 0.0, 0.0, 0.0, 0.0,
                             lat0, lon0, 15.0, 0))
    while len(items) < count:
        i = len(items)
        items.append(MissionItem(i, frame, 16, 0, 1, 1.0, 0.0, 0.0, 0.0, lat0 + 150 * i, lon0 + 80 * i,
                                 15.0, 0))
    return items


@pytest.mark.timeout(60)
@pytest.mark.parametrize("flavour", ["px4", "ardupilot"])
def test_mavsdk_uploads_downloads_and_flies_20_items(flavour: str) -> None:
    port = free_udp_port()
    link = f"udpout:127.0.0.1:{port}"
    with MockVehicle(links=[link], autopilot=flavour, speedup=40, prearm_s=1.0) as vehicle:
        sdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
        try:
            sdk.add_any_connection(f"udpin://127.0.0.1:{port}")
            system = sdk.first_autopilot(10.0)
            assert system is not None, "MAVSDK did not discover the mock as an autopilot"
            mission_raw = MissionRaw(system)
            items = mission_for(flavour, vehicle.home)
            mission_raw.upload_mission(items)
            assert len(vehicle.mission_items()) == 20

            back = mission_raw.download_mission()
            assert len(back) == len(items)
            for sent, got in zip(items, back, strict=True):
                assert [getattr(got, f) for f in FIELDS] == [getattr(sent, f) for f in FIELDS]
            currents = [got.current for got in back]
            # PX4 marks its current item; ArduPilot marks none before the mission runs.
            assert currents == ([1] + [0] * 19 if flavour == "px4" else [0] * 20)

            progress: list[tuple[int, int]] = []
            mission_raw.subscribe_mission_progress(lambda p, _ud: progress.append((p.current, p.total)))
            assert vehicle.wait_for(lambda v: v.sim_time > 2.0, 5.0)
            Action(system).arm()
            mission_raw.start_mission()
            deadline = time.monotonic() + 30
            while time.monotonic() < deadline and not mission_raw.is_mission_finished():
                time.sleep(0.1)
            assert mission_raw.is_mission_finished()
            assert progress and progress[-1] == (20, 20)
            assert vehicle.armed and not vehicle.landed
            expected_mode = "AUTO" if flavour == "ardupilot" else "AUTO.LOITER"
            assert vehicle.wait_for(lambda v: v.mode == expected_mode, 5.0)
            lat, lon, alt = vehicle.position()
            assert abs(lat - items[-1].x / 1e7) < 3e-5 and abs(lon - items[-1].y / 1e7) < 3e-5
            assert alt == pytest.approx(15.0, abs=0.5)
        finally:
            sdk.destroy()
