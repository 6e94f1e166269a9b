"""Write files so that a reader never sees half of one: temp file beside it, fsync, rename.

Missing parent folders are created. A file that cannot be written is an `OperationFailed`
("cannot write PATH: reason", exit status 1), never a traceback; commands check their
output paths with `check_output_file` / `check_output_dir` first, so a path that can never
be written is refused as bad input (exit status 2) before any work is done.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO

from uavmon.errors import BadInput, OperationFailed


def _nearest_existing(path: Path) -> Path:
    current = path.absolute()
    while not current.exists() and current != current.parent:
        current = current.parent
    return current


def _check_parent(path: Path, text: str, option: str) -> None:
    folder = _nearest_existing(path.parent)
    if not folder.is_dir():
        raise BadInput(f"{option}: cannot write {text!r}: {str(folder)!r} is not a folder")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise BadInput(f"{option}: cannot write {text!r}: {str(folder)!r} is not writable")


def check_output_file(text: str, option: str) -> Path:
    """The path of a file a command will write, or `BadInput` if it never could be."""
    if not text.strip():
        raise BadInput(f"{option}: the file name is empty")
    path = Path(text)
    if path.is_dir():
        raise BadInput(f"{option}: {text!r} is a folder, not a file")
    _check_parent(path, text, option)
    return path


def check_output_dir(text: str, option: str) -> Path:
    """The path of a folder a command will write into, or `BadInput` if it never could be."""
    if not text.strip():
        raise BadInput(f"{option}: the folder name is empty")
    path = Path(text)
    if path.exists() and not path.is_dir():
        raise BadInput(f"{option}: {text!r} exists and is not a folder")
    _check_parent(path / "x", text, option)
    return path


def _write_failed(target: Path, exc: OSError) -> OperationFailed:
    return OperationFailed(f"cannot write {str(target)!r}: {exc.strerror or exc}")


@contextlib.contextmanager
def atomic_open(path: str | os.PathLike[str], mode: str = "w", encoding: str | None = "utf-8",
                newline: str | None = None) -> Iterator[IO]:
    """Open a temporary file next to `path`; on a clean exit it replaces `path` atomically.

    On any exception the temporary file is removed and `path` is left as it was.
    """
    target = Path(path)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp_name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    except OSError as exc:
        raise _write_failed(target, exc) from None
    binary = "b" in mode
    try:
        if binary:
            handle = os.fdopen(fd, mode)
        else:
            handle = os.fdopen(fd, mode, encoding=encoding, newline=newline)
        with handle:
            yield handle
            handle.flush()
            os.fsync(handle.fileno())
        os.chmod(tmp_name, _mode_for(target))
        os.replace(tmp_name, target)
    except BaseException as exc:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp_name)
        if isinstance(exc, OSError) and exc.filename in (None, tmp_name, str(target)):
            raise _write_failed(target, exc) from None  # disk full, read-only, replaced by a folder
        raise


def _mode_for(target: Path) -> int:
    """The permissions the file would have had if opened plainly: the old file's, or 0666
    less the umask (mkstemp's own 0600 would hide a user's exported files from others)."""
    try:
        return target.stat().st_mode & 0o7777
    except FileNotFoundError:
        mask = os.umask(0o022)
        os.umask(mask)
        return 0o666 & ~mask


def write_text(path: str | os.PathLike[str], text: str, newline: str | None = "\n") -> None:
    """Atomically replace `path` with `text` (LF line endings unless told otherwise)."""
    with atomic_open(path, "w", newline=newline) as handle:
        handle.write(text)


def write_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    """Atomically replace `path` with `data`."""
    with atomic_open(path, "wb", encoding=None) as handle:
        handle.write(data)
