"""The two kinds of failure a user can meet, and the exit status each one maps to.

Every module raises these (never bare exceptions for user mistakes) so the CLI can print one
line and exit 2 for bad input or 1 for a failed operation, with no traceback.
"""

from __future__ import annotations

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_BAD_INPUT = 2


class UavmonError(Exception):
    """Base of every error uavmon reports to a user as one line."""

    exit_status = EXIT_FAILED


class BadInput(UavmonError):
    """The user gave something malformed: an option, a file, a connection string.

    The message says what is wrong and where (file, line, column, value).
    """

    exit_status = EXIT_BAD_INPUT


class OperationFailed(UavmonError):
    """A well-formed request that could not be carried out (a timeout, a refused upload)."""

    exit_status = EXIT_FAILED


def where(path: object, line: int | None = None, column: str | int | None = None) -> str:
    """Format a location prefix such as ``tracks.csv:12: column 'timestamp'``."""
    text = str(path)
    if line is not None:
        text += f":{line}"
    if column is not None:
        text += f": column {column!r}" if isinstance(column, str) else f": column {column}"
    return text
