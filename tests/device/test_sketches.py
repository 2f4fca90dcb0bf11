"""The board sketches compile, warnings as errors, against stand-in headers that
declare only what they use (device/firmware/standins/): the Due as the SAM core
builds it (gnu++11, Cortex-M3), the ESP32 in arduino-esp32 3.x's dialect with the
host compiler. Not linked, not run: the real cores download at run time."""

import re
import subprocess

import pytest

from device.emulator import FIRMWARE

pytestmark = pytest.mark.firmware


def make(*targets: str) -> subprocess.CompletedProcess:
    return subprocess.run(["make", "-C", str(FIRMWARE), "--no-print-directory", "-B", *targets],
                          capture_output=True, text=True, timeout=300)  # fmt: skip


def test_the_due_and_esp32_sketches_compile():
    result = make("sketches")
    assert result.returncode == 0, result.stderr
    for sketch in ("due", "esp32"):
        assert (FIRMWARE / "build" / "sketches" / f"{sketch}.ok").exists()


def test_the_stand_ins_refuse_what_the_real_core_lacks(tmp_path):
    """A call the stand-ins do not declare fails: they are a fence, not a wildcard."""
    wrong = tmp_path / "wrong.ino"
    wrong.write_text("void loop() { SerialUSB.writeAll(nullptr, 0); }\n")
    standins = FIRMWARE / "standins" / "sam"
    result = subprocess.run(
        ["arm-none-eabi-g++", "-std=gnu++11", "-fsyntax-only", "-I", str(standins),
         "-include", "Arduino.h", "-x", "c++", str(wrong)],
        capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert result.returncode != 0 and "writeAll" in result.stderr


def test_no_credentials_in_the_sketches():
    """The access point's name and password and the pairing key come from NVS, set
    over USB (`ocsbench device pair`): nothing in the source."""
    source = (FIRMWARE / "esp32" / "esp32.ino").read_text()
    assert "change-me" not in source and "kPassword" not in source
    assert re.search(r"softAP\(\s*\"", source) is None  # no literal name
    assert "device.pairing()" in source and "NvsStorage pairing(" in source
