"""The ESP32 sketch compiles, warnings as errors, against stand-in headers that
declare only what it uses (device/firmware/standins/), in arduino-esp32 3.x's
dialect with the host compiler. Not linked, not run: its core is not on the
registries this machine reaches. (The Due's image is built whole: test_due_image.)"""

import re
import subprocess

import pytest

from device.emulator import FIRMWARE

pytestmark = pytest.mark.firmware


def make(*targets: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        ["make", "-C", str(FIRMWARE), "--no-print-directory", "-B", *targets],
        capture_output=True,
        text=True,
        timeout=300,
    )


def test_the_esp32_sketch_compiles():
    result = make("sketches")
    assert result.returncode == 0, result.stderr
    assert (FIRMWARE / "build" / "sketches" / "esp32.ok").exists()


def test_the_stand_ins_refuse_what_the_real_core_lacks(tmp_path):
    """A call the stand-ins do not declare fails: they are a fence, not a wildcard."""
    wrong = tmp_path / "wrong.ino"
    wrong.write_text("#include <WiFi.h>\nvoid loop() { WiFi.softAPwriteAll(nullptr, 0); }\n")
    standins = FIRMWARE / "standins" / "esp32"
    result = subprocess.run(
        [
            "g++",
            "-std=gnu++2b",
            "-fsyntax-only",
            "-I",
            str(standins),
            "-include",
            "Arduino.h",
            "-x",
            "c++",
            str(wrong),
        ],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert result.returncode != 0 and "writeAll" in result.stderr


def test_no_credentials_in_the_sketches():
    """The access point's name and password and the pairing key come from NVS, set
    over USB (`ocsbench device pair`): nothing in the source."""
    source = (FIRMWARE / "esp32" / "esp32.ino").read_text()
    assert "change-me" not in source and "kPassword" not in source
    assert re.search(r"softAP\(\s*\"", source) is None  # no literal name
    assert "device.pairing()" in source and "NvsStorage pairing(" in source


def test_each_stand_in_names_the_upstream_file_it_must_match():
    """Beside what they declare, the stand-ins say which file of arduino-esp32 3.x or
    ESP-IDF 5.x it must match (what a reader checks them against)."""
    upstream = re.compile(r"(libraries/\w+/src|cores/esp32|components/[\w/]+)/\w+\.h")
    for header in sorted((FIRMWARE / "standins" / "esp32").glob("*.h")):
        assert upstream.search(header.read_text()), f"{header.name} names no upstream file"


@pytest.mark.parametrize(
    ("call", "error"),
    [
        ('WiFi.softAP("ocs", "password", 6)', "no matching function"),  # a parameter some lack
        ('bool ok = MDNS.addServiceTxt("a", "tcp", "k", "v"); (void)ok', "void value"),
        ('WiFi.softAP("ocs", "password"); MDNS.addServiceTxt("a", "tcp", "k", "v")', None),
    ],
)
def test_what_differs_between_core_releases_does_not_compile(tmp_path, call, error):
    """What every 3.x release has compiles; what only some have does not, for that
    reason (a trailing softAP parameter, the value addServiceTxt returns)."""
    wrong = tmp_path / "wrong.ino"
    wrong.write_text(f"#include <WiFi.h>\n#include <ESPmDNS.h>\nvoid loop() {{ {call}; }}\n")
    result = subprocess.run(
        [
            "g++",
            "-std=gnu++2b",
            "-fsyntax-only",
            "-I",
            str(FIRMWARE / "standins" / "esp32"),
            "-include",
            "Arduino.h",
            "-x",
            "c++",
            str(wrong),
        ],
        capture_output=True,
        text=True,
        timeout=60,
    )
    if error is None:
        assert result.returncode == 0, result.stderr
    else:
        assert result.returncode != 0 and error in result.stderr, result.stderr
