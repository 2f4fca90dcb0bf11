"""Where the files the package carries are, installed or in a clone (importlib.resources:
a wheel puts them beside the modules), and where it keeps its own: the database and the
emulator's firmware builds go to the user's data and cache folders, not into the
package (which may be read-only) nor the current folder."""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path

from device.paths import user_cache_dir, user_data_dir

# The dashboard (its HTML, CSS, JS and vendored libraries), the example vehicle and its
# curve files, and the manual as built (absent until built: `make guide`).
STATIC_DIR = Path(str(files("app") / "static"))
EXAMPLES_DIR = Path(str(files("app") / "examples"))
GUIDE_DIR = Path(str(files("app") / "guide"))


def guide_built() -> bool:
    """The manual is built where the server serves it from."""
    return (GUIDE_DIR / "index.html").is_file()


__all__ = [
    "EXAMPLES_DIR",
    "GUIDE_DIR",
    "STATIC_DIR",
    "guide_built",
    "user_cache_dir",
    "user_data_dir",
]
