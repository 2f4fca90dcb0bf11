"""The server's correction unit: a URL to reach it, and the emulator when none is given."""

from __future__ import annotations

import ipaddress
import threading
from collections.abc import Callable
from typing import Any
from urllib.parse import urlsplit

from device.client import DeviceBusy, DeviceClient, DeviceError
from device.emulator import Emulator, EmulatorError, start_emulator


class UnitLink:
    """The link to the server's correction unit, used by one request at a time (the link
    is a serial line)."""

    def __init__(self, url: str | None, key: bytes | None = None) -> None:
        self._emulator: Emulator | None = None
        self.url = url
        self._key = key  # the pairing key: a paired unit on WiFi needs it
        self._lock = threading.Lock()
        self.holder: str | None = None  # what the link is busy with, for DeviceBusy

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

    def switch(self, url: str | None, wait_s: float, then: Callable[[], None]) -> None:
        """Use the unit at `url` from now on (None: a new embedded emulator), once it
        has answered HELLO (no session: nothing on it stops). Until then, and if it
        does not answer, the link stays as it was. `then()` runs once the link has
        switched, before anything else may use it (the caller's state follows)."""
        if not self._lock.acquire(timeout=wait_s):
            raise DeviceBusy(f"{self.url}: busy with {self.holder or 'other work'}")
        try:
            if url is not None and self._is_own_emulator(url):
                # (switching to it stopped it: the link then pointed at nothing)
                raise DeviceError(
                    f"url: {url} is the embedded emulator the server already "
                    "uses (url null starts a new one)"
                )
            emulator = None
            if url is None:
                try:
                    emulator = start_emulator("host", "tcp")
                except EmulatorError as exc:
                    raise DeviceError(f"the embedded emulator did not start: {exc}") from None
                new_url = emulator.url
            else:
                new_url = url
            try:
                with DeviceClient(
                    new_url, timeout_s=0.5, retries=1, session=False, key=self._key
                ) as client:
                    client.hello()
            except DeviceError:
                if emulator is not None:
                    emulator.stop()
                raise
            old = self._emulator
            self._emulator, self.url = emulator, new_url
            if old is not None:
                old.stop()
            then()
        finally:
            self._lock.release()

    def _is_own_emulator(self, url: str) -> bool:
        """Whether `url` reaches the embedded emulator, by any loopback name."""
        if self._emulator is None or not url.startswith("socket://"):
            return False
        try:
            parts = urlsplit(url)
            own = urlsplit(self._emulator.url).port
            host, port = parts.hostname or "", parts.port
        except ValueError:
            return False
        if port != own:
            return False
        if host == "localhost":
            return True
        try:
            ip = ipaddress.ip_address(host)
        except ValueError:
            return False
        return ip.is_loopback or ip.is_unspecified

    def call(self, work, wait_s: float | None = None, session: bool = True) -> Any:
        """Run work(client) on a fresh connection; DeviceError propagates. `wait_s`:
        how long to wait for the link if other work holds it (DeviceBusy after).
        `session` False: a status read (HELLO, STATUS), which stops nothing."""
        if self.url is None:
            raise DeviceError("no device configured")
        if not self._lock.acquire(timeout=-1 if wait_s is None else wait_s):
            raise DeviceBusy(f"{self.url}: busy with {self.holder or 'other work'}")
        try:
            with DeviceClient(
                self.url, timeout_s=0.5, retries=3, session=session, key=self._key
            ) as client:
                return work(client)
        finally:
            self._lock.release()
