"""The server's correction unit: a URL to reach it, and the emulator when none is given."""

from __future__ import annotations

import threading
from typing import Any

from device.client import DeviceClient, DeviceError
from device.emulator import Emulator, start_emulator


class DeviceLink:
    """One device, used by one request at a time (the link is a serial line)."""

    def __init__(self, url: str | None) -> None:
        self._emulator: Emulator | None = None
        self.url = url
        self._lock = threading.Lock()

    def start(self) -> None:
        if self.url is None:  # the embedded default: the host build of the firmware
            self._emulator = start_emulator("host", "tcp")
            self.url = self._emulator.url

    def stop(self) -> None:
        if self._emulator is not None:
            self._emulator.stop()
            self._emulator = None

    @property
    def emulated(self) -> bool:
        return self._emulator is not None

    def call(self, work) -> Any:
        """Run work(client) on a fresh connection; DeviceError propagates."""
        if self.url is None:
            raise DeviceError("no device configured")
        with self._lock, DeviceClient(self.url, timeout_s=0.5, retries=3) as client:
            return work(client)
