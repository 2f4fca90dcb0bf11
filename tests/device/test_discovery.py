"""`ocsbench device list`: serial ports by USB IDs (not opened), URLs probed with a
read that changes nothing on a unit."""

from __future__ import annotations

import json
import socket
import subprocess
import sys
import time

import pytest
from serial.tools.list_ports_common import ListPortInfo
from zeroconf import IPVersion, ServiceInfo, Zeroconf

from device.client import DeviceClient
from device.discovery import MDNS_SERVICE, probe, serial_candidates
from device.emulator import start_emulator
from device.params import parameters_for
from device.spec import PROTOCOL_VERSION, TABLE_CRC32, StartMode
from sim import FlightConfig

KEYS = {"url", "kind", "vid", "pid", "serial_number", "description", "answered"}


def port(device: str, vid: int | None, pid: int | None, serial: str = "") -> ListPortInfo:
    info = ListPortInfo(device, skip_link_detection=True)
    info.vid, info.pid, info.serial_number, info.description = vid, pid, serial, "USB serial"
    return info


def test_known_boards_are_listed_by_usb_ids_and_not_opened():
    found = serial_candidates(
        [
            port("/dev/ttyACM0", 0x2341, 0x003E, "8573"),  # Due, native port
            port("/dev/ttyACM1", 0x2341, 0x003D),  # Due, programming port
            port("/dev/ttyUSB0", 0x10C4, 0xEA60),  # CP210x: an ESP32 board
            port("/dev/ttyUSB1", 0x046D, 0xC52B),  # a mouse receiver: not a unit
            port("/dev/ttyS0", None, None),  # no USB IDs
        ]
    )
    assert [c.url for c in found] == ["/dev/ttyACM0", "/dev/ttyACM1", "/dev/ttyUSB0"]
    assert "native USB port" in found[0].description and found[0].serial_number == "8573"
    assert "resets the board" in found[1].description
    assert not any(c.answered for c in found) and {c.kind for c in found} == {"serial"}


def test_an_mdns_interface_that_is_not_an_address_is_one_line():
    proc = subprocess.run(
        [sys.executable, "-m", "app.cli", "device", "list", "--mdns-interface", "eth0"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert "--mdns-interface: an IPv4 address, got 'eth0'" in proc.stderr


def test_a_probe_reads_without_stopping_a_stream():
    with start_emulator("host", "pty") as emu, DeviceClient(emu.url, timeout_s=1.0) as dev:
        dev.push(parameters_for(FlightConfig()))
        stream = dev.stream_reference(StartMode.PACED)
        found = probe(emu.url)
        time.sleep(0.2)
        later = stream.poll(limit=1000)
        dev.stop()
    assert found.answered and found.board == "host-pty" and found.error is None
    assert later and later[-1].seq > 5, "the stream went on"


def test_the_command_line_lists_probes_as_json():
    with start_emulator("host", "tcp") as emu:
        with DeviceClient(emu.url) as dev:
            active = f"0x{dev.push(parameters_for(FlightConfig(pitch_rad=0.6))).active_crc32:08X}"
        proc = subprocess.run(
            [
                sys.executable,
                "-m",
                "app.cli",
                "device",
                "list",
                "--json",
                "--mdns-s",
                "0",
                "--probe",
                emu.url,
                "--probe",
                "socket://127.0.0.1:1",
            ],
            capture_output=True,
            text=True,
            timeout=60,
        )
    assert proc.returncode == 0, proc.stderr
    listed = [c for c in json.loads(proc.stdout) if c["kind"] == "probe"]
    assert all(set(c) >= KEYS for c in listed)
    assert [(c["url"], c["answered"]) for c in listed] == [
        (emu.url, True),
        ("socket://127.0.0.1:1", False),
    ]
    assert "Connection refused" in listed[1]["error"]
    unit = listed[0]  # what it speaks and what set it flies, not only its name
    assert (unit["protocol_version"], unit["table_crc32"]) == (
        PROTOCOL_VERSION,
        f"0x{TABLE_CRC32:08X}",
    )
    assert unit["configured"] and unit["active_crc32"] == active
    assert f"protocol {PROTOCOL_VERSION}" in unit["description"]
    assert f"active set CRC32 {active}" in unit["description"]


@pytest.mark.slow
@pytest.mark.timing  # (a listening window; and mDNS is one multicast group per machine)
def test_a_unit_advertised_by_mdns_is_listed_and_asked():
    """A zeroconf advertisement on loopback, as the ESP32 sketch makes on its WiFi,
    for a host TCP build standing in for the unit."""
    with start_emulator("host", "tcp") as emu:
        port_number = int(emu.url.rsplit(":", 1)[1])
        zc = Zeroconf(interfaces=["127.0.0.1"], ip_version=IPVersion.V4Only)
        info = ServiceInfo(
            MDNS_SERVICE,
            f"bench-unit.{MDNS_SERVICE}",
            port=port_number,
            addresses=[socket.inet_aton("127.0.0.1")],
            server="bench-unit.local.",
            properties={"board": "esp32"},
        )
        zc.register_service(info)
        try:
            proc = subprocess.run(
                [
                    sys.executable,
                    "-m",
                    "app.cli",
                    "device",
                    "list",
                    "--json",
                    "--mdns-interface",
                    "127.0.0.1",
                    "--mdns-s",
                    "4",
                ],
                capture_output=True,
                text=True,
                timeout=60,
            )
        finally:
            zc.unregister_service(info)
            zc.close()
    assert proc.returncode == 0, proc.stderr
    listed = [c for c in json.loads(proc.stdout) if c["kind"] == "mdns"]
    assert [(c["url"], c["answered"], c["board"]) for c in listed] == [(emu.url, True, "host-tcp")]
    assert listed[0]["description"].startswith("bench-unit") and set(listed[0]) >= KEYS
