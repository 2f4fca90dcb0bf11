"""The user's own folders for this tool (platformdirs: XDG on Linux), one home for the
device layer and the server: the server's database, the emulator's firmware builds."""

from __future__ import annotations

from pathlib import Path

import platformdirs

APP_NAME = "ocs-bench"


def user_data_dir() -> Path:
    """~/.local/share/ocs-bench on Linux."""
    return Path(platformdirs.user_data_dir(APP_NAME, appauthor=False))


def user_cache_dir() -> Path:
    """~/.cache/ocs-bench on Linux."""
    return Path(platformdirs.user_cache_dir(APP_NAME, appauthor=False))
