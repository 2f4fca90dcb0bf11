"""`ocsbench device flash`: write a firmware image to a Due or an ESP32."""

from __future__ import annotations

import argparse
import subprocess
from pathlib import Path

from device import flash

from ..errors import InputError

# Writing and verifying the Due's ~74 KB takes seconds; an ESP32's merged image at
# 921,600 baud well under a minute. A tool that has not ended by then is stuck.
TOOL_TIMEOUT_S = 180.0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "flash",
        help="write the firmware to a board: the Due by its bootloader (bossac), the "
        "ESP32 with esptool",
    )
    p.add_argument("--board", required=True, choices=flash.BOARDS)
    p.add_argument(
        "--port", required=True, metavar="PORT", help="the board's serial port (/dev/ttyACM0, COM3)"
    )
    p.add_argument(
        "--usb",
        choices=flash.USB_PORTS,
        default="programming",
        help="the Due's USB port the cable is on (default: programming, through the 16U2; "
        "native: the SAM3X's own, which comes back as another port after the touch)",
    )
    p.add_argument(
        "--image",
        type=Path,
        metavar="FILE",
        help="the image to write (the Due's default: due/due.bin in the firmware's build "
        "folder, what `make -C device/firmware due` builds; the ESP32: the *.merged.bin "
        "arduino-cli builds)",
    )
    p.add_argument(
        "--dry-run",
        action="store_true",
        help="print what it would do, the exact commands, and do nothing",
    )
    p.set_defaults(run=run_flash)


def _run_tool(command: list[str]) -> int:
    try:
        return subprocess.run(command, timeout=TOOL_TIMEOUT_S).returncode
    except subprocess.TimeoutExpired:
        raise flash.FlashError(
            f"{Path(command[0]).name} did not finish within {TOOL_TIMEOUT_S:g} s: "
            "unplug the board, plug it in again and flash again"
        ) from None


def run_flash(args: argparse.Namespace) -> None:
    if args.usb != "programming" and args.board != "due":
        raise InputError("--usb: only for the Due (an ESP32 has one USB port)")
    try:
        plan = flash.plan(args.board, args.port, args.image, args.usb, tools=not args.dry_run)
    except flash.FlashError as exc:
        raise InputError(str(exc)) from None
    if args.dry_run:
        for step in plan.describe():
            print(step)
        return
    print(
        f"flashing {plan.image} ({plan.image.stat().st_size:,} B) into the {plan.board} "
        f"on {plan.port}"
    )
    port = flash.run(plan, _run_tool)
    print(f"flashed through {port}: the {plan.board} boots the new firmware")
