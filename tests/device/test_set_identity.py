"""A set is known by its values, not its CRC32: a set whose CRC32 was forged equal to
the active one's (four chosen bytes) is activated like any other, the re-push of the
original restores it, and the unit's count of activations tells every change, on
every firmware target and with a paired unit, across restarts."""

from __future__ import annotations

from pathlib import Path

import pytest

from device import protocol
from device.client import DeviceClient, ProtocolMismatch
from device.emulator import start_emulator
from device.params import crc_of, parameters_for
from device.spec import EARLIER_TABLE_CRC32, MsgType, Nak
from sim import FlightConfig

from .fake_unit import fake_unit
from .forge import with_crc32
from .test_pairing import KEY, paired_record  # noqa: F401 (a fixture)

OPERATOR = parameters_for(FlightConfig(pitch_rad=0.6, wind_mps=5.0))
# Another rocket (40 kg, 15 m/s off the launcher) under the operator's CRC32.
TAMPERED = with_crc32({**OPERATOR, "mass_kg": 40.0, "launch_speed_mps": 15.0}, crc_of(OPERATOR))


def landing_m(dev: DeviceClient) -> float:
    stream = dev.stream_reference()
    for _ in stream:
        pass
    return stream.end.landing_range_m


def test_the_forged_set_is_another_set():
    assert crc_of(TAMPERED) == crc_of(OPERATOR) and TAMPERED != OPERATOR


def test_a_set_under_the_active_crc32_is_activated_and_the_original_restored(client):
    first = client.push(OPERATOR)
    assert first.committed
    flies = landing_m(client)
    tampered = client.push(TAMPERED)  # another host's, under the same CRC32
    assert tampered.committed and tampered.activations == first.activations + 1
    assert abs(landing_m(client) - flies) > 1_000  # it flies the tampered rocket now
    again = client.push(OPERATOR)  # the operator pushes again: the unit takes it
    assert again.committed and again.activations == first.activations + 2
    assert landing_m(client) == flies
    same = client.push(OPERATOR)  # the same values again: nothing is activated
    assert same.committed and same.activations == again.activations


def test_a_paired_unit_takes_the_operator_s_set_back_after_a_tampered_usb_commit(
    tmp_path: Path,
    paired_record: Path,  # noqa: F811
):
    flash = tmp_path / "flash.bin"
    with (
        start_emulator("host", "tcp", storage=flash, pairing=paired_record) as wifi,
        DeviceClient(wifi.url, key=KEY) as operator,
    ):
        pushed = operator.push(OPERATOR)
        flies = landing_m(operator)
    with (  # the USB link takes unsigned commits: someone with the unit in hand
        start_emulator("host", "pty", storage=flash, pairing=paired_record) as usb,
        DeviceClient(usb.url) as hand,
    ):
        assert hand.push(TAMPERED).activations == pushed.activations + 1
    with (
        start_emulator("host", "tcp", storage=flash, pairing=paired_record) as wifi,
        DeviceClient(wifi.url, key=KEY) as operator,
    ):
        status = operator.status()  # signed: the count survived the restarts
        assert status.activations == pushed.activations + 1
        assert status.active_crc32 == crc_of(OPERATOR)  # (what a CRC32 alone would trust)
        assert abs(landing_m(operator) - flies) > 1_000
        again = operator.push(OPERATOR)
        assert again.committed and again.activations == pushed.activations + 2
        assert landing_m(operator) == flies


def test_the_count_starts_at_zero_and_is_kept_with_the_set(tmp_path: Path):
    flash = tmp_path / "flash.bin"
    with start_emulator("host", "tcp", storage=flash) as emu, DeviceClient(emu.url) as dev:
        assert dev.status().activations == 0
        assert dev.push(OPERATOR).activations == 1
    with start_emulator("host", "tcp", storage=flash) as emu, DeviceClient(emu.url) as dev:
        assert dev.status().activations == 1 and dev.hello().configured


def _older_unit(msg: protocol.Message) -> bytes:
    """A unit of protocol 4 as a host of protocol 5 meets it: HELLO answered (its
    layout is every version's), anything else refused for its version byte."""
    if msg.type == MsgType.HELLO:
        return protocol.encode(
            MsgType.HELLO_REPLY,
            msg.request_id,
            version=4,
            protocol_version=4,
            param_count=255,
            max_body=96,
            table_crc32=EARLIER_TABLE_CRC32,
            active_crc32=0,
            configured=0,
            firmware_version="0.4",
            board="host",
        )
    return protocol.encode(
        MsgType.NAK, msg.request_id, version=4, reason=Nak.BAD_VERSION, rejected_type=msg.type
    )


def test_a_unit_of_the_earlier_protocol_is_told_it_needs_the_new_firmware():
    with fake_unit(_older_unit) as url, pytest.raises(ProtocolMismatch) as refused:
        DeviceClient(url, timeout_s=1.0)
    message = str(refused.value)
    assert "\n" not in message and "protocol 4, older than this host's 5" in message
    assert "needs the new firmware" in message and "ocsbench device flash" in message
