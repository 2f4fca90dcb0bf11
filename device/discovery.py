"""Finding correction units: serial ports by USB vendor and product, ESP32 units
advertised on the network by mDNS (`_ocsbench._tcp`), and URLs tried with a read
(HELLO), which changes nothing on a unit and stops nothing.

    found, why_not_mdns = find_units()  # serial ports and mDNS units; probe(url) for more

A listed serial port is not opened: opening the Due's programming port resets the
board. `probe` it to ask — but not one another program is using: a serial port has
no guests, and a second reader takes bytes from the first. An mDNS unit is asked
(it is on TCP: a read there is a guest's and takes nothing from the holder).
"""

from __future__ import annotations

import time
from collections.abc import Iterable
from dataclasses import asdict, dataclass, replace

from serial.tools import list_ports
from serial.tools.list_ports_common import ListPortInfo
from zeroconf import InterfaceChoice, IPVersion, ServiceBrowser, ServiceListener, Zeroconf

from .client import DeviceClient, DeviceError, ProtocolMismatch

# USB vendor and product IDs of the boards and bridges a unit is found behind.
KNOWN_USB: dict[tuple[int, int], str] = {
    (0x2341, 0x003E): "Arduino Due, native USB port (SerialUSB): use this one",
    (0x2341, 0x003D): "Arduino Due, programming port (opening it resets the board)",
    (0x10C4, 0xEA60): "CP210x USB-UART bridge (ESP32 boards)",
    (0x1A86, 0x7523): "CH340 USB-UART bridge (ESP32 boards)",
    (0x1A86, 0x55D4): "CH9102 USB-UART bridge (ESP32 boards)",
    (0x0403, 0x6001): "FTDI FT232 USB-UART bridge",
    (0x303A, 0x1001): "Espressif native USB (ESP32-S3/C3)",
}
PROBE_TIMEOUT_S = 0.3  # per try; two tries
MDNS_SERVICE = "_ocsbench._tcp.local."
MDNS_LISTEN_S = 1.5  # how long to listen for advertisements
MDNS_MAX_UNITS = 8  # a flood of advertisements is cut here (each is asked: ≤ ~5 s)


@dataclass(frozen=True)
class Candidate:
    url: str
    kind: str  # "serial" | "mdns" | "probe"
    vid: int | None = None
    pid: int | None = None
    serial_number: str | None = None
    description: str = ""
    answered: bool = False  # a unit answered HELLO (a listed serial port is not asked)
    board: str | None = None
    firmware_version: str | None = None
    protocol_version: int | None = None
    table_crc32: str | None = None
    configured: bool | None = None
    active_crc32: str | None = None  # None: nothing active (or not asked)
    error: str | None = None

    def as_dict(self) -> dict:
        return asdict(self)


def serial_candidates(ports: Iterable[ListPortInfo] | None = None) -> list[Candidate]:
    """The serial ports whose USB IDs are a known board or bridge (`ports`: what
    pyserial lists on this OS by default)."""
    out = []
    for port in list_ports.comports() if ports is None else ports:
        known = KNOWN_USB.get((port.vid, port.pid)) if port.vid is not None else None
        if known is None:
            continue
        out.append(
            Candidate(
                url=port.device,
                kind="serial",
                vid=port.vid,
                pid=port.pid,
                serial_number=port.serial_number,
                description=f"{known}; {port.description}",
            )
        )
    return out


def probe(url: str, timeout_s: float = PROBE_TIMEOUT_S) -> Candidate:
    """Ask `url` for HELLO (no session: nothing on the unit changes or stops)."""
    try:
        with DeviceClient(url, timeout_s=timeout_s, retries=1, session=False) as dev:
            info = dev.hello()
    except ProtocolMismatch as exc:  # a unit, of another firmware
        return _answered(url, exc.info, error=str(exc))
    except DeviceError as exc:
        return Candidate(url=url, kind="probe", error=str(exc))
    return _answered(url, info)


def _answered(url: str, info, error: str | None = None) -> Candidate:
    """A unit that answered HELLO: who it is, what it speaks, what set it flies."""
    active = f"0x{info.active_crc32:08X}" if info.configured else None
    return Candidate(
        url=url,
        kind="probe",
        answered=True,
        board=info.board,
        firmware_version=info.firmware_version,
        protocol_version=info.protocol_version,
        table_crc32=f"0x{info.table_crc32:08X}",
        configured=info.configured,
        active_crc32=active,
        error=error,
        description=f"{info.board}, firmware {info.firmware_version}, protocol "
        f"{info.protocol_version}, table 0x{info.table_crc32:08X}, "
        + (f"active set CRC32 {active}" if active else "no active set"),
    )


class _Names(ServiceListener):
    def __init__(self) -> None:
        self.names: list[str] = []

    def add_service(self, zc: Zeroconf, type_: str, name: str) -> None:
        if name not in self.names and len(self.names) < MDNS_MAX_UNITS:
            self.names.append(name)

    def update_service(self, zc: Zeroconf, type_: str, name: str) -> None:
        self.add_service(zc, type_, name)

    def remove_service(self, zc: Zeroconf, type_: str, name: str) -> None:
        pass


def mdns_candidates(
    listen_s: float = MDNS_LISTEN_S, interfaces: list[str] | None = None
) -> list[Candidate]:
    """Units advertising `_ocsbench._tcp` within `listen_s` (IPv4; `interfaces`:
    addresses to listen on, all by default), each asked with HELLO. OSError (no
    network to listen on) propagates for the caller to say so."""
    zc = Zeroconf(interfaces=interfaces or InterfaceChoice.All, ip_version=IPVersion.V4Only)
    try:
        names = _Names()
        browser = ServiceBrowser(zc, MDNS_SERVICE, names)
        time.sleep(listen_s)
        browser.cancel()
        found = []
        for name in names.names:
            info = zc.get_service_info(MDNS_SERVICE, name, timeout=1000)
            addresses = info.parsed_addresses(IPVersion.V4Only) if info else []
            if info is None or not addresses or not info.port:
                continue
            asked = probe(f"socket://{addresses[0]}:{info.port}")
            unit = name.removesuffix("." + MDNS_SERVICE)
            described = f"{unit} ({asked.description})" if asked.description else unit
            found.append(replace(asked, kind="mdns", description=described))
        return found
    finally:
        zc.close()


def find_units(
    mdns_s: float = MDNS_LISTEN_S, interfaces: list[str] | None = None
) -> tuple[list[Candidate], str | None]:
    """Serial candidates, then mDNS units heard within `mdns_s` (0: not listened for),
    and why mDNS was not searched when it could not be (no network to listen on)."""
    found = serial_candidates()
    if mdns_s <= 0:
        return found, None
    try:
        found += mdns_candidates(mdns_s, interfaces)
    except (OSError, RuntimeError, ValueError) as exc:
        return found, f"mDNS not searched: {exc}"
    return found, None
