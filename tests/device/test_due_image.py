"""The Due image built by the project itself against the real Arduino SAM core 1.6.12
(`make -C device/firmware due SAM_CORE=DIR`), as its platform.txt and boards.txt build
it: the sketch and the portable core with warnings as errors, the core's own sources,
libsam and the variant's flash.ld; due.elf, due.bin and a map."""

from __future__ import annotations

import os
import re
import struct
import subprocess
from pathlib import Path

import pytest

from device.emulator import FIRMWARE

pytestmark = pytest.mark.firmware

ROOT = FIRMWARE.parents[1]
# The README's figures are this toolchain's (another compiler lays the image out
# otherwise): Debian's arm-none-eabi-gcc.
MEASURED_WITH = "12.2.1"


def sam_core() -> Path | None:
    """The core the Makefile builds against (SAM_CORE, else the first it finds: ../shared
    beside the clone, the Arduino IDE's folder), None when it holds none."""
    found = subprocess.run(
        ["make", "-s", "-C", str(FIRMWARE), "--no-print-directory", "sam-core"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    core = Path(found.stdout.strip())
    return core if (core / "platform.txt").is_file() else None


def missing() -> str:
    given = os.environ.get("SAM_CORE")
    where = f"SAM_CORE={given}" if given else "the places `make -C device/firmware sam-core` looks"
    return f"SAM_CORE is missing: no Arduino SAM core 1.6.12 at {where}: the Due image is not built"


def make_due(core: Path, build: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [
            "make",
            "-C",
            str(FIRMWARE),
            "--no-print-directory",
            "due",
            f"SAM_CORE={core}",
            f"BUILD={build}",
        ],
        capture_output=True,
        text=True,
        timeout=600,
    )


@pytest.fixture(scope="module")
def image(tmp_path_factory) -> Path:
    core = sam_core()
    if core is None:
        if os.environ.get("CI") == "true":
            pytest.fail(missing())
        pytest.skip(missing())
    build = tmp_path_factory.mktemp("due-build")
    result = make_due(core, build)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    return build / "due"


def symbol(mapfile: str, name: str) -> int:
    found = re.search(rf"^\s+0x([0-9a-f]+)\s+(?:PROVIDE \()?{name}\b", mapfile, re.M)
    assert found, f"{name} not in the map"
    return int(found.group(1), 16)


def test_the_due_image_is_built_and_starts_where_the_core_says(image):
    for name in ("due.elf", "due.bin", "due.map"):
        assert (image / name).is_file(), name
    mapfile = (image / "due.map").read_text()
    binary = (image / "due.bin").read_bytes()
    stack_top, reset = struct.unpack_from("<II", binary, 0)  # the vector table's first words
    assert stack_top == symbol(mapfile, "_estack") == 0x20088000  # the top of its 96 KB
    flash = 0x00080000
    assert flash <= reset - 1 < flash + len(binary) and reset & 1, "a Thumb reset handler"
    boards = (sam_core() / "boards.txt").read_text()
    maximum = re.search(r"^arduino_due_x\.upload\.maximum_size=(\d+)", boards, re.M)
    assert len(binary) <= int(maximum.group(1))
    # The project's code is in it: the sketch's entry points and the portable core.
    symbols = subprocess.run(
        ["arm-none-eabi-nm", "-C", str(image / "due.elf")],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    for name in ("setup", "loop", "ocs::Device::", "Reset_Handler", "USBDevice"):
        assert name in symbols, name


def test_the_readme_gives_the_images_flash_and_ram_use(image):
    """The figures the manual prints are this build's: flash (text and initialised
    data), static RAM and the margin left to the stack and heap, read from the map."""
    mapfile = (image / "due.map").read_text()
    sizes = subprocess.run(
        ["arm-none-eabi-size", "-A", str(image / "due.elf")],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    section = {m.group(1): int(m.group(2)) for m in re.finditer(r"^(\.\w+)\s+(\d+)", sizes, re.M)}
    flash = section[".text"] + section[".relocate"]
    assert flash == len((image / "due.bin").read_bytes())
    static_ram = symbol(mapfile, "_end") - symbol(mapfile, "_srelocate")
    margin = symbol(mapfile, "_estack") - symbol(mapfile, "_end")
    compiler = subprocess.run(
        ["arm-none-eabi-gcc", "-dumpversion"], capture_output=True, text=True, check=True
    ).stdout.strip()
    if compiler != MEASURED_WITH:
        message = f"the figures are arm-none-eabi-gcc {MEASURED_WITH}'s; this is {compiler}"
        if os.environ.get("CI") == "true":
            pytest.fail(message)
        pytest.skip(message)
    readme = (ROOT / "docs" / "reference" / "unit.md").read_text()
    for figure in (flash, static_ram, margin):
        assert f"{figure:,} B" in readme, f"{figure:,} B not in docs/reference/unit.md"


def test_a_missing_core_is_one_line(tmp_path):
    result = make_due(tmp_path / "no-core", tmp_path / "build")
    assert result.returncode != 0
    said = (result.stdout + result.stderr).strip().splitlines()
    assert len(said) == 1 and "*** SAM_CORE: no Arduino SAM core 1.6.12 at " in said[0], said
    assert result.stdout == "", "nothing was compiled"
