"""Record a MAVLink session as a telemetry log (.tlog) that pymavlink's mavlogdump reads.

A tlog is a plain sequence of records: an 8-byte big-endian timestamp in microseconds since
the Unix epoch, then one raw MAVLink frame exactly as on the wire (signature included).
Both directions go in, as MAVProxy and QGroundControl write them.

The log is a stream, not a finished document, so it is not written through
`uavmon.atomic` (a flight killed half-way must still leave everything it recorded):
records are buffered in memory and handed to the OS a whole number of records at a time
with one `os.write`, every `flush_interval_s` and on close. An interrupted session therefore
leaves a valid log of everything up to the last flush; no record is ever cut in half.
Signing keys never reach it: only frames are recorded, and the key is not in a frame.
"""

from __future__ import annotations

import os
import struct
import threading
import time
from pathlib import Path

from uavmon.errors import OperationFailed

_STAMP = struct.Struct(">Q")


class TlogWriter:
    """Thread-safe tlog recorder; `record(frame)` from any thread, `close()` at the end."""

    def __init__(self, path: str | os.PathLike[str], flush_interval_s: float = 0.25) -> None:
        self.path = Path(path)
        self.flush_interval_s = flush_interval_s
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._fd: int | None = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
        except OSError as exc:
            raise OperationFailed(f"--tlog: cannot write {str(self.path)!r}: {exc.strerror}") from exc
        self._lock = threading.Lock()
        self._pending = bytearray()
        self._last_flush = time.monotonic()
        self.records = 0

    def record(self, frame: bytes, when_s: float | None = None) -> None:
        """Append one frame stamped with `when_s` (Unix seconds; now if None)."""
        usec = int((time.time() if when_s is None else when_s) * 1e6)
        with self._lock:
            if self._fd is None:
                return
            self._pending += _STAMP.pack(usec)
            self._pending += frame
            self.records += 1
            if time.monotonic() - self._last_flush >= self.flush_interval_s:
                self._flush_locked()

    def flush(self) -> None:
        with self._lock:
            self._flush_locked()

    def _flush_locked(self) -> None:
        self._last_flush = time.monotonic()
        if self._fd is None or not self._pending:
            return
        data = bytes(self._pending)
        self._pending.clear()
        view = memoryview(data)
        while view:
            written = os.write(self._fd, view)
            view = view[written:]

    def close(self) -> None:
        with self._lock:
            if self._fd is None:
                return
            self._flush_locked()
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> TlogWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
