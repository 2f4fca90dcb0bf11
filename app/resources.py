"""Where the files the package carries are, installed or in a clone (importlib.resources:
a wheel puts them beside the modules), and where it keeps its own: the database and the
emulator's firmware builds go to the user's data and cache folders, not into the
package (which may be read-only) nor the current folder."""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path

import platformdirs

APP_NAME = "ocs-bench"
# The dashboard (its HTML, CSS, JS and vendored libraries), the example vehicle and its
# curve files, and the manual as built (absent until built: `make guide`).
STATIC_DIR = Path(str(files("app") / "static"))
EXAMPLES_DIR = Path(str(files("app") / "examples"))
GUIDE_DIR = Path(str(files("app") / "guide"))


def user_data_dir() -> Path:
    """The user's data folder for this tool (XDG on Linux: ~/.local/share/ocs-bench)."""
    return Path(platformdirs.user_data_dir(APP_NAME, appauthor=False))


def user_cache_dir() -> Path:
    """The user's cache folder for this tool (XDG on Linux: ~/.cache/ocs-bench)."""
    return Path(platformdirs.user_cache_dir(APP_NAME, appauthor=False))
