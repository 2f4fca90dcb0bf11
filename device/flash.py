"""Writing a firmware image to a board: the Due through its SAM-BA bootloader (the
1200-baud touch, then Debian's `bossac` 1.9.1), the ESP32 with `esptool`.

A plan is built first (what is touched, what is waited for, the exact command), so
`--dry-run` prints what a real flash would run, and tests check it without a board.
"""

from __future__ import annotations

import errno
import importlib.util
import os
import shutil
import sys
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

import serial
from serial.tools import list_ports

from .emulator import FIRMWARE, build_dir
from .errors import DeviceError

BOARDS = ("due", "esp32")
USB_PORTS = ("programming", "native")
# The image `make -C device/firmware due` builds.
DUE_IMAGE = build_dir() / "due" / "due.bin"
# The Due's bootloader takes the 1200-baud touch as "erase and start SAM-BA"; through
# the programming port the 16U2 does it, natively the sketch's USB stack does.
TOUCH_BAUD = 1200
# After a touch through the programming port: the 16U2 erases the SAM3X and resets it
# into SAM-BA on the same port (boards.txt: wait_for_upload_port=false).
SETTLE_S = 0.5
# Natively the SAM3X leaves USB and comes back as SAM-BA's own port (boards.txt:
# wait_for_upload_port=true); the Arduino IDE waits this long for it.
REENUMERATE_S = 10.0
POLL_S = 0.25
ESP32_BAUD = 921_600
MERGED_AT = "0x0"  # a merged image holds the bootloader, partitions and app at their offsets


class FlashError(DeviceError):
    """Flashing cannot go on; the message is one line saying why and what to do."""


@dataclass(frozen=True)
class FlashPlan:
    board: str
    port: str
    image: Path
    command: tuple[str, ...]
    touch: bool  # the 1200-baud touch first
    wait_for_new_port: bool  # the board comes back on another port after the touch

    def describe(self) -> list[str]:
        """The steps, as a dry run prints them (and which tool is not installed)."""
        steps = []
        if not os.path.isabs(self.command[0]):
            steps.append(f"({self.command[0]} is not installed: it would run as below)")
        if self.touch:
            steps.append(f"open {self.port} at {TOUCH_BAUD} baud, close it: erase, start SAM-BA")
            steps.append(
                f"wait up to {REENUMERATE_S:g} s for the bootloader's port to appear"
                if self.wait_for_new_port
                else f"wait {SETTLE_S:g} s"
            )
        steps.append(" ".join(_quoted(part) for part in self.command))
        return steps


def _quoted(part: str) -> str:
    return part if part and all(c.isalnum() or c in "-_=./:,+@" for c in part) else repr(part)


def plan(
    board: str, port: str, image: Path | None, usb: str = "programming", *, tools: bool = True
) -> FlashPlan:
    """What flashing `image` (default: the Due's build) into `board` on `port` runs.
    `tools` False (a dry run): a tool that is not installed is named, not refused."""
    if board not in BOARDS:
        raise FlashError(f"--board: {board!r} is not one of {', '.join(BOARDS)}")
    if not port:
        raise FlashError("--port: required (the board's serial port, /dev/ttyACM0, COM3)")
    if os.path.exists(port):
        # /dev/serial/by-id/… is a link: the port list names the device it points at
        port = os.path.realpath(port)
    if board == "due":
        if image is None:
            return _due_plan(port, _fresh(DUE_IMAGE), usb, tools)
        return _due_plan(port, image, usb, tools)
    if image is None:
        raise FlashError(
            "--image: required for the ESP32 (the *.merged.bin arduino-cli builds "
            "with --export-binaries)"
        )
    return _esp32_plan(port, image, tools)


def _fresh(image: Path) -> Path:
    """The Due's own build, refused when it is older than the sources it is built from
    (it would flash a firmware that is no longer this one)."""
    if image.is_file():
        sources = [
            p
            for folder in ("OcsCore", "due")
            for p in (FIRMWARE / folder).rglob("*")
            if p.is_file()
        ]
        newest = max((p.stat().st_mtime for p in sources), default=0.0)
        if image.stat().st_mtime < newest:
            raise FlashError(
                f"--image: {image} is older than the firmware's sources: build it again "
                "(`make -C device/firmware due SAM_CORE=DIR`) or give --image"
            )
    return image


def _image(path: Path, how: str) -> Path:
    if not path.is_file():
        raise FlashError(f"--image: no image at {path}: {how}")
    if path.stat().st_size == 0:
        raise FlashError(f"--image: {path} is empty")
    return path


def _due_plan(port: str, image: Path, usb: str, tools: bool) -> FlashPlan:
    if usb not in USB_PORTS:
        raise FlashError(f"--usb: {usb!r} is not one of {', '.join(USB_PORTS)}")
    image = _image(image, "build it (`make -C device/firmware due SAM_CORE=DIR`) or give --image")
    bossac = _tool("bossac", "Debian's package bossa-cli (apt-get install bossa-cli)", tools)
    native = usb == "native"
    # bossac 1.9.1's own flags: the port is given as found after the touch (run()
    # replaces it when the board came back elsewhere).
    command = (
        *bossac,
        f"--port={port}",
        f"--usb-port={1 if native else 0}",
        "--erase",
        "--write",
        "--verify",
        "--boot=1",
        "--reset",
        str(image),
    )
    return FlashPlan("due", port, image, command, touch=True, wait_for_new_port=native)


def _esp32_plan(port: str, image: Path, tools: bool) -> FlashPlan:
    image = _image(image, "give the *.merged.bin arduino-cli built")
    # The esptool beside this Python (the [esp32] extra, in the tool's own venv: pipx),
    # else one on PATH.
    esptool = (
        (sys.executable, "-m", "esptool")
        if _importable("esptool")
        else _tool(
            "esptool",
            "pip install 'ocs-bench[esp32]' (or pip install esptool)",
            tools,
            also=("esptool.py",),
        )
    )
    command = (
        *esptool,
        "--chip",
        "esp32",
        "--port",
        port,
        "--baud",
        str(ESP32_BAUD),
        "write-flash",
        MERGED_AT,
        str(image),
    )
    return FlashPlan("esp32", port, image, command, touch=False, wait_for_new_port=False)


def _importable(module: str) -> bool:
    try:
        return importlib.util.find_spec(module) is not None
    except (ImportError, ValueError):
        return False


def _tool(name: str, how: str, required: bool, also: Iterable[str] = ()) -> tuple[str]:
    for candidate in (name, *also):
        found = shutil.which(candidate)
        if found:
            return (found,)
    if not required:
        return (name,)
    raise FlashError(f"{name} is not installed: {how}")


def touch(port: str) -> None:
    """The 1200-baud touch: open the port at 1200 baud, drop DTR, close it."""
    try:
        link = serial.Serial(port, TOUCH_BAUD)
    except (serial.SerialException, OSError) as exc:
        raise FlashError(f"--port: cannot open {port}: {exc}") from None
    try:
        link.dtr = False
    except OSError as exc:
        # A port without modem lines (a pseudo-terminal): closing it is the touch (on a
        # USB CDC port the close drops DTR too), as pyserial's own open treats it.
        if exc.errno not in (errno.EINVAL, errno.ENOTTY):
            raise FlashError(f"--port: {port}: {exc}") from None
    finally:
        link.close()


def serial_ports() -> set[str]:
    return {p.device for p in list_ports.comports()}


def wait_for_port(
    port: str,
    before: set[str],
    ports: Callable[[], set[str]] = serial_ports,
    timeout_s: float = REENUMERATE_S,
) -> str:
    """The port the board came back on after a touch: a port that was not there before
    (SAM-BA's), or the same one once it has left and come back; at the deadline the
    same one if it is there, as the Arduino IDE decides."""
    deadline = time.monotonic() + timeout_s
    gone = False
    while True:
        now = ports()
        new = sorted(now - before)
        if new:
            return new[0]
        gone = gone or port not in now
        if gone and port in now:
            return port
        if time.monotonic() >= deadline:
            if port in now:
                return port
            raise FlashError(
                f"the board did not come back after the {TOUCH_BAUD}-baud touch within "
                f"{timeout_s:g} s: press ERASE, then RESET, and flash again with --usb programming"
            )
        time.sleep(POLL_S)


def run(flash: FlashPlan, runner: Callable[[list[str]], int]) -> str:
    """Touch, wait, write; returns the port written through. `runner` runs the
    command (its exit status)."""
    port = flash.port
    command = list(flash.command)
    if flash.touch:
        before = serial_ports()
        touch(port)
        if flash.wait_for_new_port:
            port = wait_for_port(port, before)
            command = [f"--port={port}" if c.startswith("--port=") else c for c in command]
        else:
            time.sleep(SETTLE_S)
    status = runner(command)
    if status != 0:
        tool = Path(command[0]).name
        raise FlashError(f"{tool} failed (exit status {status}): see its output above")
    return port
