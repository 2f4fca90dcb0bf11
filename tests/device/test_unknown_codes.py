"""What a peer says is not trusted: codes this host does not know (another firmware,
an mDNS advertiser on the WiFi that is no unit) get one line naming the code and
never end `device list` (the real unit beside it is still listed); control
characters in its board and firmware names are printed escaped."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from device import protocol
from device.client import DeviceClient, UnknownCode
from device.emulator import start_emulator
from device.spec import PROTOCOL_VERSION, TABLE_CRC32, MsgType

from .fake_unit import fake_unit


def nak_99(msg: protocol.Message) -> bytes:
    return protocol.encode(MsgType.NAK, msg.request_id, reason=99, rejected_type=msg.type)


def unit_saying(board: str = "x", state: int = 0):
    """A unit in every way but what it says: its board name, its STATUS's state."""

    def answer(msg: protocol.Message) -> bytes:
        if msg.type == MsgType.HELLO:
            return protocol.encode(
                MsgType.HELLO_REPLY,
                msg.request_id,
                protocol_version=PROTOCOL_VERSION,
                param_count=255,
                max_body=96,
                table_crc32=TABLE_CRC32,
                active_crc32=0,
                configured=0,
                firmware_version="1\x07",
                board=board,
            )
        return status_reply(msg, state)

    return answer


def status_reply(msg: protocol.Message, state: int) -> bytes:
    return protocol.encode(
        MsgType.STATUS_REPLY,
        msg.request_id,
        configured=0,
        active_crc32=0,
        state=state,
        sessions=1,
        streams_dropped=0,
        frames_lost=0,
        flights_failed=0,
        busy_refused=0,
        boots=0,
        storage=0,
        paired=0,
        key_id=0,
        wifi_set=0,
        auth_refused=0,
        activations=0,
        mac=bytes(16),
    )


@pytest.mark.parametrize(
    ("answer", "words"),
    [(nak_99, "unknown NAK reason code 99"), (unit_saying(state=9), "unknown unit state code 9")],
)
def test_an_unknown_code_is_one_line_naming_it(answer, words):
    with (
        fake_unit(answer) as url,
        pytest.raises(UnknownCode) as refused,
        DeviceClient(url, timeout_s=1.0, session=False) as dev,
    ):
        dev.hello()
        dev.status()
    assert words in str(refused.value) and "\n" not in str(refused.value)


def test_control_characters_from_a_unit_are_printed_escaped():
    with fake_unit(unit_saying(board="host\x1b[2J")) as url:
        proc = subprocess.run(
            [sys.executable, "-m", "app.cli", "device", "info", "--port", url],
            capture_output=True,
            text=True,
            timeout=60,
        )
    assert proc.returncode == 0, proc.stderr
    assert "\x1b" not in proc.stdout and "\x07" not in proc.stdout
    assert "host\\x1b[2J" in proc.stdout and "1\\x07" in proc.stdout


def test_a_peer_with_unknown_codes_does_not_end_the_list():
    with start_emulator("host", "tcp") as emu, fake_unit(nak_99) as liar:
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
                liar,
                "--probe",
                emu.url,
            ],
            capture_output=True,
            text=True,
            timeout=60,
        )
    assert proc.returncode == 0 and "Traceback" not in proc.stderr, proc.stderr
    listed = {c["url"]: c for c in json.loads(proc.stdout) if c["kind"] == "probe"}
    assert "unknown NAK reason code 99" in listed[liar]["error"]
    assert listed[emu.url]["answered"] and listed[emu.url]["error"] is None
