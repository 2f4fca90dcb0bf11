"""requirements/lock.txt, what `make` installs, holds every dependency pyproject.toml
names (the extras' too) at a version within its range, each with its hashes."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

from packaging.markers import Marker
from packaging.requirements import Requirement
from packaging.version import Version

ROOT = Path(__file__).resolve().parents[1]
LOCK = ROOT / "requirements" / "lock.txt"


def locked() -> dict[str, list[tuple[Version, Marker | None]]]:
    pins: dict[str, list[tuple[Version, Marker | None]]] = {}
    entries = re.split(r"\n(?=[A-Za-z0-9])", LOCK.read_text())
    for entry in entries:
        found = re.match(r"([A-Za-z0-9_.\-]+)==([^\s;\\]+)(?:\s*;\s*([^\\\n]+))?", entry)
        if not found:
            continue
        assert "--hash=sha256:" in entry, f"{found.group(1)} has no hash"
        name = re.sub(r"[-_.]+", "-", found.group(1)).lower()
        marker = Marker(found.group(3).strip()) if found.group(3) else None
        pins.setdefault(name, []).append((Version(found.group(2)), marker))
    return pins


def test_every_dependency_is_locked_within_its_range():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    wanted = list(project["dependencies"])
    for extra in project["optional-dependencies"].values():
        wanted += [r for r in extra if not r.startswith(project["name"] + "[")]
    pins = locked()
    here = {
        "python_full_version": "3.11.2",
        "python_version": "3.11",
        "sys_platform": "linux",
        "platform_system": "Linux",
        "implementation_name": "cpython",
        "platform_python_implementation": "CPython",
        "platform_machine": "x86_64",
        "os_name": "posix",
        "extra": "",
    }
    for text in wanted:
        requirement = Requirement(text)
        name = re.sub(r"[-_.]+", "-", requirement.name).lower()
        assert name in pins, f"{name} is not in the lock: make lock"
        versions = [v for v, marker in pins[name] if marker is None or marker.evaluate(here)]
        assert versions, f"{name}: no pin for Python 3.11 on Linux"
        for version in versions:
            assert requirement.specifier.contains(version, prereleases=True), (
                f"{name}=={version} is outside {requirement.specifier}: make lock"
            )
