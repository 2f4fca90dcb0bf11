"""The firmware's core is one Arduino library, device/firmware/OcsCore: `make library`
zips it as the Arduino IDE and arduino-cli install it, and in a clone the Makefile
generates its header again when device/spec.py is newer than it (an installed
package builds the header it carries)."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

from device import codegen
from device.emulator import FIRMWARE

LIBRARY = FIRMWARE / "OcsCore"
HEADER = codegen.HEADER.relative_to(FIRMWARE.parents[1])  # from the repository's root
# library.properties' fields, Arduino library specification 1.5 (the IDE refuses a
# library without the first seven).
REQUIRED = (
    "name",
    "version",
    "author",
    "maintainer",
    "sentence",
    "paragraph",
    "url",
    "category",
    "architectures",
)
# The environment a make of these tests runs in: no PYTHON or variables of a make above.
ENV = {
    k: v for k, v in os.environ.items() if k not in ("PYTHON", "MAKEFLAGS", "MFLAGS", "MAKELEVEL")
}


def make(folder: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        ["make", "-C", str(folder), "--no-print-directory", *args],
        capture_output=True,
        text=True,
        timeout=120,
        env=ENV,
    )


def properties(text: str) -> dict[str, str]:
    lines = (line.partition("=") for line in text.splitlines() if line and line[0] != "#")
    return {key.strip(): value.strip() for key, _, value in lines}


def test_the_library_zip_holds_the_properties_and_every_source(tmp_path):
    done = make(FIRMWARE, "library", f"BUILD={tmp_path}", f"PYTHON={sys.executable}", "REGENERATE=")
    assert done.returncode == 0, done.stderr
    with zipfile.ZipFile(tmp_path / "OcsCore.zip") as zipped:
        files = {n: zipped.read(n) for n in zipped.namelist() if not n.endswith("/")}
    # One folder, named as the library: what "Add .ZIP Library" installs.
    assert {name.split("/")[0] for name in files} == {"OcsCore"}
    props = properties(files["OcsCore/library.properties"].decode())
    assert [field for field in REQUIRED if field not in props] == []
    assert props["name"] == "OcsCore" and props["includes"] == "OcsCore.h"
    assert set(props["architectures"].split(",")) == {"sam", "esp32"}
    # The version is the firmware's, the one each board reports in HELLO.
    for sketch in ("due/due.ino", "esp32/esp32.ino"):
        said = re.search(r'ocs::Device device\("([^"]+)"', (FIRMWARE / sketch).read_text())
        assert said and said.group(1) == props["version"], sketch
    # Every source of the library, as the tree has it (the generated header included),
    # and nothing else.
    sources = {
        f"OcsCore/{p.relative_to(LIBRARY)}": p.read_bytes()
        for p in sorted(LIBRARY.rglob("*"))
        if p.is_file()
    }
    assert files == sources
    assert "OcsCore/src/OcsCore.h" in files  # the header named after it (1.5 format: src/)
    header = f"OcsCore/{codegen.HEADER.relative_to(LIBRARY)}"
    assert files[header].decode() == codegen.render()


def test_the_sketches_carry_no_copy_of_the_core():
    for sketch in ("due", "esp32"):
        assert sorted(p.name for p in (FIRMWARE / sketch).iterdir()) == [f"{sketch}.ino"]
        assert "#include <OcsCore.h>" in (FIRMWARE / sketch / f"{sketch}.ino").read_text()


def _tree(tmp_path: Path, clone: bool) -> Path:
    """The firmware folder beside a stand-in device/spec.py and device/codegen.py (whose
    run writes a marker into the header) and sim/, as a clone (pyproject.toml and .venv
    two folders up) or as an installed package (neither)."""
    root = tmp_path / ("clone" if clone else "site-packages")
    shutil.copytree(FIRMWARE, root / "device" / "firmware", ignore=shutil.ignore_patterns("build"))
    (root / "device" / "__init__.py").write_text("")
    (root / "device" / "spec.py").write_text("")
    (root / "sim").mkdir()
    (root / "sim" / "atmosphere.py").write_text("")
    (root / "device" / "codegen.py").write_text(
        f"from pathlib import Path\nPath({str(HEADER)!r}).write_text('// again\\n')\n"
    )
    if clone:
        (root / "pyproject.toml").write_text("")
        (root / ".venv" / "bin").mkdir(parents=True)
        (root / ".venv" / "bin" / "python").symlink_to(sys.executable)
    header = root / HEADER
    os.utime(header, (1_000_000, 1_000_000))  # older than the stand-in spec.py
    return root


def test_a_clone_generates_the_header_again_when_spec_is_newer(tmp_path):
    root = _tree(tmp_path, clone=True)
    firmware = root / "device" / "firmware"
    header = root / HEADER
    # Every build is preceded by it, with the clone's .venv Python, from its root.
    for target in ("host", "qemu", "guards", "sketches", "fuzz-build", "library"):
        planned = make(firmware, "-n", target, f"BUILD={tmp_path / 'build'}").stdout
        python = root / ".venv" / "bin" / "python"
        first = planned.split("\n")[0]  # (the header's recipe, first of all)
        assert first.startswith(f"cd ../.. && if {python} -c"), target
        assert f"{python} -m device.codegen" in planned.split("\nfi\n")[0] + "\n", target
    ran = make(firmware, str(header.relative_to(firmware)))
    assert ran.returncode == 0, ran.stderr
    assert header.read_text() == "// again\n"
    assert header.stat().st_mtime >= (root / "device" / "spec.py").stat().st_mtime
    # Now newer than spec.py and codegen.py: nothing to do.
    target = str(header.relative_to(firmware))
    assert make(firmware, "-q", target).returncode == 0
    # A sim module spec.py reads from (the air, the bounds) newer: made again.
    sources = [
        root / "device" / "spec.py",
        root / "device" / "codegen.py",
        root / "sim" / "atmosphere.py",
    ]
    header.write_text("// before\n")
    for path in sources:
        os.utime(path, (2_000_000, 2_000_000))
    os.utime(header, (3_000_000, 3_000_000))
    assert make(firmware, "-q", target).returncode == 0
    os.utime(root / "sim" / "atmosphere.py", (4_000_000, 4_000_000))
    assert make(firmware, "-q", target).returncode == 1
    assert make(firmware, target).returncode == 0 and header.read_text() == "// again\n"
    assert make(firmware, "-q", target).returncode == 0
    assert "device.codegen" not in make(firmware, "-n", "host", "REGENERATE=").stdout


def test_a_clone_without_the_projects_packages_builds_the_header_as_committed(tmp_path):
    """A fresh clone's firmware built before `make` at the top: checked out after the
    header, the sim modules are newer, and a Python without pydantic cannot run
    codegen: one warning line, and the committed header is built."""
    root = _tree(tmp_path, clone=True)
    python = root / ".venv" / "bin" / "python"
    python.unlink()
    python.write_text("#!/bin/sh\nexit 1\n")  # (a Python that lacks the packages)
    python.chmod(0o755)
    firmware, header = root / "device" / "firmware", root / HEADER
    before = header.read_text()
    ran = make(firmware, str(header.relative_to(firmware)))
    assert ran.returncode == 0, ran.stderr
    assert "warning:" in ran.stdout and "lacks the project's packages" in ran.stdout
    assert header.read_text() == before


def test_an_installed_package_builds_the_header_it_carries(tmp_path):
    root = _tree(tmp_path, clone=False)
    firmware = root / "device" / "firmware"
    header = root / HEADER
    planned = make(firmware, "-n", "host", f"BUILD={tmp_path / 'build'}")
    assert planned.returncode == 0 and "device.codegen" not in planned.stdout
    assert "ocs-device-host" in planned.stdout
    assert make(firmware, str(header.relative_to(firmware))).returncode == 0
    assert header.read_text() == codegen.render()
