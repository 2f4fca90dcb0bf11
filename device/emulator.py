"""Build and start the firmware on this machine; hand back the URL to connect to.

with start_emulator("host", "tcp") as emu:
    DeviceClient(emu.url).hello()
"""

from __future__ import annotations

import subprocess
import threading
from dataclasses import dataclass, field
from pathlib import Path

FIRMWARE = Path(__file__).parent / "firmware"
HOST_BINARY = FIRMWARE / "build" / "host" / "ocs-device-host"
TARGETS = ("host",)
TRANSPORTS = ("pty", "tcp")


class EmulatorError(RuntimeError):
    pass


def build(target: str = "host") -> Path:
    """`make` the target's firmware (a no-op when it is up to date)."""
    if target not in TARGETS:
        raise EmulatorError(f"target: {target!r} is not one of {', '.join(TARGETS)}")
    proc = subprocess.run(
        ["make", "-C", str(FIRMWARE), "--no-print-directory", target],
        capture_output=True,
        text=True,
    )
    if proc.returncode != 0:
        raise EmulatorError(f"building the {target} firmware failed:\n{proc.stderr.strip()}")
    return HOST_BINARY


@dataclass
class Emulator:
    """A running firmware process; `url` is what DeviceClient connects to."""

    target: str
    transport: str
    url: str
    process: subprocess.Popen = field(repr=False)

    def stop(self) -> None:
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()

    def __enter__(self) -> Emulator:
        return self

    def __exit__(self, *exc) -> None:
        self.stop()


def start_emulator(target: str = "host", transport: str = "pty", port: int = 0) -> Emulator:
    """Build if needed, start, and wait for the firmware to print its URL."""
    if transport not in TRANSPORTS:
        raise EmulatorError(f"transport: {transport!r} is not one of {', '.join(TRANSPORTS)}")
    if not 0 <= port <= 65535:
        raise EmulatorError(f"port: {port} is not in 0..65535")
    binary = build(target)
    args = [str(binary), "--pty"] if transport == "pty" else [str(binary), "--tcp", str(port)]
    process = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    line: list[str] = []
    reader = threading.Thread(target=lambda: line.append(process.stdout.readline()), daemon=True)
    reader.start()
    reader.join(timeout=10)
    url = line[0].strip() if line else ""
    if not url:
        process.kill()
        err = process.stderr.read().strip() if process.poll() is not None else "no output"
        raise EmulatorError(f"the {target} firmware did not start: {err}")
    return Emulator(target, transport, url, process)
