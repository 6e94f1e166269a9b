"""MAVLink 2 message signing: read the secret key, and set a connection up to use it.

The key is 32 bytes, given as 64 hex digits on the command line (``--signing-key HEX``) or in
a file (``--signing-key-file F``: 64 hex digits on its first non-empty line, as the mock
reads it, or exactly 32 raw bytes). The key itself never appears in an error message, a log line or a tlog:
messages about a bad key say only how long it was or which character was wrong.

With a key, every frame we send is signed, and frames from the vehicle must be signed with
the same key; unsigned ones are dropped (only RADIO_STATUS from a telemetry radio, which
cannot sign, is let through) and counted so a failed connection can say why.
"""

from __future__ import annotations

import os
import string
from pathlib import Path

from uavmon.errors import BadInput

KEY_BYTES = 32
RADIO_STATUS_ID = 109
_HEX = set(string.hexdigits)


class SigningKey:
    """A 32-byte secret whose repr and str never show it."""

    __slots__ = ("_secret",)

    def __init__(self, secret: bytes) -> None:
        if len(secret) != KEY_BYTES:
            raise ValueError("signing key must be 32 bytes")
        self._secret = bytes(secret)

    @property
    def secret(self) -> bytes:
        return self._secret

    def __repr__(self) -> str:
        return "SigningKey(<hidden>)"

    __str__ = __repr__


def parse_key_hex(text: str, option: str = "--signing-key") -> SigningKey:
    """64 hex digits -> key; `BadInput` otherwise (without echoing the digits)."""
    digits = text.strip()
    if digits.lower().startswith("0x"):
        digits = digits[2:]
    for index, char in enumerate(digits):
        if char not in _HEX:
            raise BadInput(f"{option}: the key has a character that is not a hex digit at "
                           f"position {index + 1}")
    if len(digits) != 2 * KEY_BYTES:
        raise BadInput(f"{option}: expected {2 * KEY_BYTES} hex digits (a 32-byte key), "
                       f"got {len(digits)}")
    return SigningKey(bytes.fromhex(digits))


def read_key_file(path: str | os.PathLike[str], option: str = "--signing-key-file") -> SigningKey:
    """A key file: 64 hex digits on its first non-empty line, or exactly 32 raw bytes."""
    file = Path(path)
    try:
        data = file.read_bytes()
    except OSError as exc:
        raise BadInput(f"{option}: cannot read {str(file)!r}: {exc.strerror}") from exc
    try:
        lines = [line.strip() for line in data.decode("ascii").splitlines() if line.strip()]
    except UnicodeDecodeError:
        lines = []
    if lines and len(lines[0]) == 2 * KEY_BYTES and set(lines[0]) <= _HEX:
        return SigningKey(bytes.fromhex(lines[0]))
    if len(data) == KEY_BYTES:
        return SigningKey(data)
    raise BadInput(f"{option}: {str(file)!r} holds neither 64 hex digits on its first line nor "
                   f"32 raw bytes ({len(data)} bytes)")


def key_from_options(hex_key: str | None, key_file: str | None) -> SigningKey | None:
    """The key from ``--signing-key`` or ``--signing-key-file`` (not both), or None."""
    if hex_key is not None and key_file is not None:
        raise BadInput("--signing-key and --signing-key-file: give one, not both")
    if hex_key is not None:
        return parse_key_hex(hex_key)
    if key_file is not None:
        return read_key_file(key_file)
    return None


def _allow_unsigned(_mav: object, msg_id: int) -> bool:
    """pymavlink's allow_unsigned_callback: only a radio's RADIO_STATUS may come unsigned."""
    return msg_id == RADIO_STATUS_ID


def setup_signing(connection, key: SigningKey, link_id: int = 1) -> None:
    """Sign everything we send on `connection` and require signed frames back.

    The initial timestamp is pymavlink's default, the wall clock in 10 µs units since
    2015-01-01, which keeps increasing across restarts of the ground station as the
    protocol requires; `link_id` distinguishes our links to the same vehicle.
    """
    connection.setup_signing(key.secret, sign_outgoing=True, allow_unsigned_callback=_allow_unsigned,
                             link_id=link_id)


def signing_rejections(connection) -> tuple[int, int]:
    """(unsigned frames dropped, wrongly signed frames dropped) so far on `connection`."""
    signing = connection.mav.signing
    if signing.secret_key is None:
        return (0, 0)
    wrong = signing.badsig_count
    return (max(0, signing.reject_count - wrong), wrong)
