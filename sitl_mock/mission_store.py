"""The vehicle's mission, fence and rally lists, optionally kept in a file across restarts.

An autopilot keeps its mission in flash (ArduPilot) or on the SD card (PX4 dataman), so a
vehicle that reboots still has it. `--mission-store FILE` gives the mock the same memory: the
file is rewritten atomically after every completed write, and read back at start.
"""

from __future__ import annotations

import json
from dataclasses import asdict, fields
from pathlib import Path

from uavmon.atomic import check_output_file, write_text
from uavmon.errors import BadInput
from uavmon.mission.items import MissionItem, MissionType

STORE_FORMAT = "sitl_mock-mission-store"
STORE_VERSION = 1
_ITEM_FIELDS = [f.name for f in fields(MissionItem)]


def _number(value: object) -> int | float:
    """An item field as the file holds it: a JSON number (not a string, a bool or null)."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ValueError(f"expected a number, got {value!r}")
    return value


class MissionStore:
    """Three item lists (by MAV_MISSION_TYPE) and the file that mirrors them, if any."""

    def __init__(self, path: str | Path | None = None, autopilot: str = "") -> None:
        self.path = Path(path) if path is not None else None
        self.autopilot = autopilot
        self.lists: dict[int, list[MissionItem]] = {t: [] for t in MissionType}
        self.current_seq = 0
        if self.path is not None:
            check_output_file(str(self.path), "--mission-store")
            if self.path.exists():
                self._load()

    def items(self, mission_type: int) -> list[MissionItem]:
        return self.lists[mission_type]

    def replace(self, mission_type: int, items: list[MissionItem]) -> None:
        self.lists[mission_type] = list(items)
        self.save()

    def save(self) -> None:
        if self.path is None:
            return
        doc = {
            "format": STORE_FORMAT,
            "version": STORE_VERSION,
            "autopilot": self.autopilot,
            "current_seq": self.current_seq,
            "lists": {MissionType(t).name.lower(): [asdict(i) for i in items]
                      for t, items in self.lists.items()},
        }
        write_text(self.path, json.dumps(doc, indent=1) + "\n")

    def _load(self) -> None:
        assert self.path is not None
        where = str(self.path)
        try:
            doc = json.loads(self.path.read_text(encoding="utf-8"))
        except OSError as exc:
            raise BadInput(f"--mission-store {where}: cannot read: {exc.strerror or exc}") from None
        except (UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise BadInput(f"--mission-store {where}: not a mission store file ({exc})") from None
        if not isinstance(doc, dict) or doc.get("format") != STORE_FORMAT:
            raise BadInput(f"--mission-store {where}: not a {STORE_FORMAT} file")
        if doc.get("autopilot") not in ("", self.autopilot):
            raise BadInput(f"--mission-store {where}: written by a {doc.get('autopilot')} vehicle, "
                           f"this one is {self.autopilot}")
        lists = doc.get("lists", {})
        for t in MissionType:
            raw = lists.get(t.name.lower(), [])
            try:
                self.lists[t] = [MissionItem(**{k: _number(item[k]) for k in _ITEM_FIELDS}) for item in raw]
            except (KeyError, TypeError, ValueError) as exc:
                raise BadInput(f"--mission-store {where}: malformed {t.name.lower()} item ({exc})") from None
        current = doc.get("current_seq", 0)
        self.current_seq = current if isinstance(current, int) else 0
