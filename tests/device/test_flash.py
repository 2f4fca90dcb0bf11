"""`ocsbench device flash`, without a board: the 1200-baud touch seen on the other side
of a pseudo-terminal, the exact commands for the Due (Debian's bossac 1.9.1, which
takes them and speaks SAM-BA to the port) and the ESP32 (esptool), the port the Due
comes back on, and a missing tool or image in one line each."""

from __future__ import annotations

import os
import pty
import select
import shutil
import subprocess
import sys
import termios
import threading
import time
from pathlib import Path

import pytest

from device import flash

BOSSAC = shutil.which("bossac")  # Debian's bossa-cli: `make test` installs it


@pytest.fixture
def line():
    """A pseudo-terminal: (the board's side, the port's name)."""
    master, slave = pty.openpty()
    yield master, os.ttyname(slave)
    os.close(slave)
    os.close(master)


@pytest.fixture
def image(tmp_path) -> Path:
    path = tmp_path / "due.bin"
    path.write_bytes(bytes(range(256)) * 4)
    return path


def speed(master: int) -> int:
    return termios.tcgetattr(master)[5]  # the port's output speed, as the slave set it


def test_the_touch_opens_the_port_at_1200_baud(line):
    master, port = line
    assert speed(master) != termios.B1200
    flash.touch(port)
    assert speed(master) == termios.B1200


def test_a_port_that_cannot_be_opened_is_one_line(tmp_path):
    with pytest.raises(flash.FlashError, match=r"^--port: cannot open .*no-such-port"):
        flash.touch(str(tmp_path / "no-such-port"))


@pytest.mark.firmware  # (Debian's bossac: `make test` installs it)
def test_the_due_commands_are_bossacs_own(image):
    programming = flash.plan("due", "/dev/ttyACM0", image, "programming")
    assert programming.command == (
        BOSSAC,
        "--port=/dev/ttyACM0",
        "--usb-port=0",
        "--erase",
        "--write",
        "--verify",
        "--boot=1",
        "--reset",
        str(image),
    )
    assert programming.touch and not programming.wait_for_new_port
    native = flash.plan("due", "/dev/ttyACM0", image, "native")
    assert "--usb-port=1" in native.command and native.wait_for_new_port
    steps = native.describe()
    assert steps[0] == "open /dev/ttyACM0 at 1200 baud, close it: erase, start SAM-BA"
    assert steps[1] == "wait up to 10 s for the bootloader's port to appear"
    assert steps[2].endswith(f"--usb-port=1 --erase --write --verify --boot=1 --reset {image}")


@pytest.mark.firmware  # (Debian's bossac: `make test` installs it)
def test_flashing_touches_then_runs_bossac_which_speaks_sam_ba(line, image):
    """The whole programming-port path on a pseudo-terminal: the touch, then the real
    bossac with the planned flags; it takes every one of them and asks the port for
    SAM-BA's version (no board answers: "No device found")."""
    master, port = line
    heard = bytearray()
    stop = threading.Event()

    def board() -> None:
        while not stop.is_set():
            ready, _, _ = select.select([master], [], [], 0.1)
            if ready:
                try:
                    heard.extend(os.read(master, 1024))
                except OSError:
                    return

    listener = threading.Thread(target=board, daemon=True)
    listener.start()
    ran: list[list[str]] = []

    def runner(command: list[str]) -> int:
        ran.append(command)
        assert speed(master) == termios.B1200, "touched before bossac runs"
        done = subprocess.run(command, capture_output=True, text=True, timeout=60)
        assert "unrecognized" not in done.stderr and "extra arguments" not in done.stderr
        assert f"No device found on {port}" in done.stdout + done.stderr
        return done.returncode

    with pytest.raises(flash.FlashError, match=r"^bossac failed \(exit status 1\)"):
        flash.run(flash.plan("due", port, image), runner)
    stop.set()
    listener.join(5)
    assert ran and ran[0][1] == f"--port={port}"
    assert b"N#" in heard and b"V#" in heard  # SAM-BA: normal mode, version


def test_the_esp32_command_is_the_installed_esptools_own(image):
    """The esptool beside this Python (the [esp32] extra) writes the merged image at 0x0;
    the real esptool takes the command's options and subcommand."""
    planned = flash.plan("esp32", "/dev/ttyUSB0", image)
    assert planned.command == (
        sys.executable,
        "-m",
        "esptool",
        "--chip",
        "esp32",
        "--port",
        "/dev/ttyUSB0",
        "--baud",
        "921600",
        "write-flash",
        "0x0",
        str(image),
    )
    assert not planned.touch
    assert planned.describe() == [" ".join(planned.command)]
    asked = subprocess.run(
        [*planned.command[:-2], "--help"], capture_output=True, text=True, timeout=60
    )
    assert asked.returncode == 0, asked.stderr
    assert "Usage: python -m esptool write-flash" in asked.stdout
    assert "deprecated" not in (asked.stdout + asked.stderr).lower()


@pytest.mark.parametrize(
    ("board", "message"),
    [
        ("due", "bossac is not installed: Debian's package bossa-cli (apt-get install bossa-cli)"),
        (
            "esp32",
            "esptool is not installed: pip install 'ocs-bench[esp32]' (or pip install esptool)",
        ),
    ],
)
def test_a_missing_tool_is_one_line(board, message, image, tmp_path, monkeypatch):
    monkeypatch.setenv("PATH", str(tmp_path))  # nothing on it
    monkeypatch.setitem(sys.modules, "esptool", None)  # (as if not installed here)
    with pytest.raises(flash.FlashError) as caught:
        flash.plan(board, "/dev/ttyACM0", image)
    assert str(caught.value) == message
    # A dry run names it and shows what would run.
    steps = flash.plan(board, "/dev/ttyACM0", image, tools=False).describe()
    tool = message.split()[0]
    assert steps[0] == f"({tool} is not installed: it would run as below)"
    assert steps[-1].startswith(f"{tool} ")


def test_the_dues_own_build_older_than_its_sources_is_refused(tmp_path, monkeypatch):
    built = tmp_path / "due.bin"
    built.write_bytes(b"\x00" * 64)
    monkeypatch.setattr(flash, "DUE_IMAGE", built)
    os.utime(built, (0, 0))  # built before the sources were last changed
    with pytest.raises(flash.FlashError, match=r"is older than the firmware's sources: build it"):
        flash.plan("due", "/dev/ttyACM0", None)
    os.utime(built)  # now: newer than every source
    assert flash.plan("due", "/dev/ttyACM0", None).image == built
    os.utime(built, (0, 0))  # an image given is the operator's own: taken as it is
    assert flash.plan("due", "/dev/ttyACM0", built).image == built


def test_a_missing_image_is_one_line(tmp_path):
    with pytest.raises(flash.FlashError) as caught:
        flash.plan("due", "/dev/ttyACM0", tmp_path / "due.bin")
    assert str(caught.value) == (
        f"--image: no image at {tmp_path / 'due.bin'}: build it "
        "(`make -C device/firmware due SAM_CORE=DIR`) or give --image"
    )
    with pytest.raises(flash.FlashError, match=r"^--image: required for the ESP32"):
        flash.plan("esp32", "/dev/ttyUSB0", None)
    empty = tmp_path / "empty.bin"
    empty.touch()
    with pytest.raises(flash.FlashError, match=r"^--image: .*empty\.bin is empty$"):
        flash.plan("due", "/dev/ttyACM0", empty)


def test_the_native_port_comes_back_as_the_arduino_ide_decides():
    """A new port (SAM-BA's) is the one; the same port counts once it has left and come
    back; at the deadline the same port if it is there, else one line saying what to do."""
    lists = iter([{"/dev/ttyACM0"}, set(), {"/dev/ttyACM1"}])
    assert flash.wait_for_port("/dev/ttyACM0", {"/dev/ttyACM0"}, lambda: next(lists), 5) == (
        "/dev/ttyACM1"
    )
    lists = iter([{"/dev/ttyACM0"}, set(), set(), {"/dev/ttyACM0"}])
    assert flash.wait_for_port("/dev/ttyACM0", {"/dev/ttyACM0"}, lambda: next(lists), 5) == (
        "/dev/ttyACM0"
    )
    start = time.monotonic()
    assert flash.wait_for_port("/dev/ttyACM0", {"/dev/ttyACM0"}, lambda: {"/dev/ttyACM0"}, 0.5) == (
        "/dev/ttyACM0"
    )
    assert time.monotonic() - start >= 0.5  # it waited for the port to leave first
    with pytest.raises(flash.FlashError, match=r"did not come back .* within 0.5 s: press ERASE"):
        flash.wait_for_port("/dev/ttyACM0", {"/dev/ttyACM0"}, set, 0.5)


def cli(*args: str, env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "app.cli", "device", "flash", *args],
        capture_output=True,
        text=True,
        timeout=60,
        env=env,
    )


def test_the_command_line_dry_run_and_its_refusals(image):
    done = cli("--board", "due", "--port", "/dev/ttyACM0", "--image", str(image), "--dry-run")
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines() == flash.plan("due", "/dev/ttyACM0", image).describe()
    refused = cli("--board", "esp32", "--port", "/dev/ttyUSB0", "--usb", "native", "--dry-run")
    assert refused.returncode == 2
    assert refused.stderr == (
        "ocsbench device: error: --usb: only for the Due (an ESP32 has one USB port)\n"
    )
    missing = cli("--board", "due", "--port", "/dev/ttyACM0", "--image", "/no/due.bin")
    assert missing.returncode == 2 and missing.stderr.count("\n") == 1
    assert missing.stderr.startswith("ocsbench device: error: --image: no image at /no/due.bin")
