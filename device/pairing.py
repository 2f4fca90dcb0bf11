"""The pairing key on the host: read from a file, never from a command line.

A key file holds the 32-byte key as 64 hex digits (a newline may follow). Like an
SSH private key it must be readable by its owner only: a key file others can read
is refused, with the command that fixes it. `new_key_file` writes a fresh random
key that way. The server takes its key file from OCS_DEVICE_KEY_FILE.
"""

from __future__ import annotations

import os
import secrets
import stat
from pathlib import Path

from .spec import KEY_BYTES, PASSWORD_MAX, PASSWORD_MIN, SSID_MAX, key_id

KEY_FILE_ENV = "OCS_DEVICE_KEY_FILE"


class KeyFileError(ValueError):
    """A key file that cannot be used; the message names the file and the fix."""


def _read_private(path: Path, what: str) -> str:
    """The text of a file only its owner may read (checked on the open file)."""
    try:
        with open(path, encoding="ascii", errors="strict") as f:
            mode = os.fstat(f.fileno()).st_mode
            text = f.read(4096)
    except FileNotFoundError:
        raise KeyFileError(f"{what} {path}: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise KeyFileError(f"{what} {path}: cannot be read ({exc})") from None
    if os.name == "posix" and mode & (stat.S_IRWXG | stat.S_IRWXO):
        raise KeyFileError(
            f"{what} {path}: readable by others (mode {stat.S_IMODE(mode):o}); "
            f"run `chmod 600 {path}`"
        )
    return text


def read_key_file(path: str | os.PathLike) -> bytes:
    path = Path(path)
    digits = _read_private(path, "key file").strip()
    try:
        key = bytes.fromhex(digits)
    except ValueError:
        key = b""
    if len(key) != KEY_BYTES or len(digits) != 2 * KEY_BYTES:
        raise KeyFileError(f"key file {path}: must hold {2 * KEY_BYTES} hex digits, one key")
    if not any(key):
        raise KeyFileError(f"key file {path}: an all-zero key is not a key")
    return key


def read_secret_line(path: str | os.PathLike) -> str:
    """The first line of a file only its owner may read (a WiFi password)."""
    return _read_private(Path(path), "file").split("\n", 1)[0].rstrip("\r")


def new_key_file(path: str | os.PathLike) -> bytes:
    """A fresh random key written to a new file only its owner can read."""
    path = Path(path)
    key = secrets.token_bytes(KEY_BYTES)
    try:
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    except FileExistsError:
        raise KeyFileError(
            f"key file {path}: exists already; pair with it, or choose another"
        ) from None
    except OSError as exc:
        raise KeyFileError(f"key file {path}: cannot be created ({exc})") from None
    with os.fdopen(fd, "w", encoding="ascii") as f:
        f.write(key.hex() + "\n")
    return key


def key_label(key_id_value: int) -> str:
    """How a key is named on a screen: its id, not its bytes."""
    return f"{key_id_value:08X}" if key_id_value else "none"


def label_of(key: bytes) -> str:
    return key_label(key_id(key))


def ssid_problem(ssid: str) -> str | None:
    """What the unit would refuse in an access point's name (its BAD_VALUE), else None."""
    size = len(ssid.encode())
    return None if 1 <= size <= SSID_MAX else f"1-{SSID_MAX} bytes, got {size}"


def password_problem(password: str) -> str | None:
    """What the unit would refuse in a WPA2 passphrase (its BAD_VALUE), else None."""
    if PASSWORD_MIN <= len(password) <= PASSWORD_MAX and all(" " <= c <= "~" for c in password):
        return None
    return f"{PASSWORD_MIN}-{PASSWORD_MAX} printable ASCII characters (WPA2)"
