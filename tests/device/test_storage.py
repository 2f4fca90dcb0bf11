"""The committed set across restarts: the host build keeps it in a file, the QEMU
build in a semihosting file (mps2-an385 has no emulated flash), both standing in
for the board's flash. A record that does not check is discarded, never loaded."""

from __future__ import annotations

import struct
import zlib

import pytest

from device.client import DeviceClient
from device.emulator import EmulatorError, start_emulator
from device.params import crc_of, parameters_for
from device.spec import EARLIER_TABLE_CRC32, PARAMETERS, TABLE_CRC32, StorageState
from sim import FlightConfig

BUILDS = [("host", "tcp"), ("host", "pty"), ("qemu", "tcp")]
IDS = [f"{t}-{tr}" for t, tr in BUILDS]
VALUES = parameters_for(FlightConfig(pitch_rad=0.6, wind_mps=7.0))


def record(
    values: dict[str, float],
    boots: int = 1,
    table: int | None = None,
    activations: int = 1,
    earlier: bool = False,
    active_crc32: int | None = None,
) -> bytes:
    """A stored record as PROTOCOL.md lays it out (magic "OCS5", table CRC32, boots,
    configured, activations, the values, the record's CRC32), written here by hand.
    `earlier`: the earlier layout (magic "OCSS", protocol 4's table, the values' CRC32
    where the activations are now)."""
    if earlier:
        field = crc_of(values) if active_crc32 is None else active_crc32
        head = (0x5353434F, EARLIER_TABLE_CRC32 if table is None else table, boots, 1, field)
    else:
        head = (0x3553434F, TABLE_CRC32 if table is None else table, boots, 1, activations)
    body = struct.pack("<IIIBI", *head)
    body += struct.pack(f"<{len(PARAMETERS)}d", *(values[p.name] for p in PARAMETERS))
    return body + struct.pack("<I", zlib.crc32(body))


def status_after_boot(target, transport, flash):
    with start_emulator(target, transport, storage=flash) as emu, DeviceClient(emu.url) as dev:
        return dev.status(), dev.hello()


@pytest.mark.parametrize("target,transport", BUILDS, ids=IDS)
def test_a_committed_set_survives_a_restart(tmp_path, target, transport):
    flash = tmp_path / "flash.bin"
    with start_emulator(target, transport, storage=flash) as emu, DeviceClient(emu.url) as dev:
        first = dev.status()
        assert (first.storage, first.boots, first.configured) == (StorageState.EMPTY, 1, False)
        assert dev.push(VALUES).committed
        assert dev.status().storage == StorageState.STORED
        before = [s.f_m for s in dev.stream_reference()]
    with start_emulator(target, transport, storage=flash) as emu, DeviceClient(emu.url) as dev:
        status = dev.status()
        assert (status.storage, status.boots, status.configured) == (StorageState.LOADED, 2, True)
        assert dev.hello().active_crc32 == crc_of(VALUES)
        assert dev.get("pitch_rad") == VALUES["pitch_rad"]  # staged = active, as at a session
        after = [s.f_m for s in dev.stream_reference()]  # no COMMIT needed
    assert after == before


@pytest.mark.parametrize("target,transport", [BUILDS[0], BUILDS[2]], ids=[IDS[0], IDS[2]])
@pytest.mark.parametrize(
    "damage",
    [
        "a flipped bit",
        "cut short",
        "another table",
        "a set the rules refuse",
        "a wrong block CRC32",
        "a value out of bounds",
        "a subnormal value",
        "a curve's count beyond its table",
        "a curve the rules refuse",
        "a site the rules refuse",
        "a wind profile the rules refuse",
    ],
)
def test_a_stored_copy_that_does_not_check_is_discarded(tmp_path, target, transport, damage):
    flash = tmp_path / "flash.bin"
    good = record(VALUES, boots=5)
    if damage == "a flipped bit":
        bad = bytearray(good)
        bad[40] ^= 0x04
        flash.write_bytes(bytes(bad))
    elif damage == "cut short":
        flash.write_bytes(good[:-9])
    elif damage == "another table":
        flash.write_bytes(record(VALUES, boots=5, table=TABLE_CRC32 ^ 1))
    elif damage == "a set the rules refuse":  # a valid record: propellant heavier than the rocket
        flash.write_bytes(record({**VALUES, "fuel_mass_kg": VALUES["mass_kg"] * 2}, boots=5))
    elif damage == "a wrong block CRC32":
        flash.write_bytes(record(VALUES, boots=5, earlier=True, active_crc32=crc_of(VALUES) ^ 1))
    elif damage == "a value out of bounds":  # pitch 90°, beyond the table's 85°
        flash.write_bytes(record({**VALUES, "pitch_rad": 1.5707963}, boots=5))
    elif damage == "a curve's count beyond its table":  # checked before the curve is read
        flash.write_bytes(record({**VALUES, "thrust_points": 1e9}, boots=5))
    elif damage == "a curve the rules refuse":  # a thrust point past the count
        flash.write_bytes(record({**VALUES, "thrust_time_s[7]": 3.0}, boots=5))
    elif damage == "a site the rules refuse":  # sea-level pressure at 3 km
        flash.write_bytes(record({**VALUES, "site_altitude_m": 3_000.0}, boots=5))
    elif damage == "a wind profile the rules refuse":  # heights not increasing
        flash.write_bytes(record({**VALUES, "wind_points": 2.0, "wind_mps[1]": 4.0}, boots=5))
    else:
        flash.write_bytes(record({**VALUES, "wind_mps[0]": 5e-324}, boots=5))
    status, info = status_after_boot(target, transport, flash)
    assert status.storage == StorageState.DISCARDED and not status.configured
    assert not info.configured and info.active_crc32 == 0
    assert flash.read_bytes()[:4] == b"OCS5"  # rewritten whole, unconfigured


@pytest.mark.parametrize("target,transport", [BUILDS[0], BUILDS[2]], ids=[IDS[0], IDS[2]])
def test_a_discarded_record_is_reported_until_a_set_is_committed(tmp_path, target, transport):
    flash = tmp_path / "flash.bin"
    damaged = bytearray(record(VALUES, boots=5))
    damaged[40] ^= 0x04  # a flipped bit: the record does not check, its boot count neither
    flash.write_bytes(bytes(damaged))
    for boot in (1, 2, 3):  # not only at the first boot after the damage
        status, _ = status_after_boot(target, transport, flash)
        assert (status.storage, status.boots) == (StorageState.DISCARDED, boot)
    with start_emulator(target, transport, storage=flash) as emu, DeviceClient(emu.url) as dev:
        assert dev.push(VALUES).committed and dev.status().storage == StorageState.STORED
    status, _ = status_after_boot(target, transport, flash)
    assert (status.storage, status.boots) == (StorageState.LOADED, 5)  # (boot 4 committed)


def test_a_valid_record_written_by_hand_loads(tmp_path):
    """The layout the README and PROTOCOL.md state is the one the firmware reads."""
    flash = tmp_path / "flash.bin"
    flash.write_bytes(record(VALUES, boots=41))
    status, info = status_after_boot("host", "tcp", flash)
    assert (status.storage, status.boots) == (StorageState.LOADED, 42)
    assert info.configured and info.active_crc32 == crc_of(VALUES)


def test_the_earlier_layout_loads_and_is_rewritten_in_this_one(tmp_path):
    """A unit flashed with this firmware keeps the set its earlier firmware stored (the
    same parameters): activation 1 of the count that starts with it."""
    flash = tmp_path / "flash.bin"
    flash.write_bytes(record(VALUES, boots=7, earlier=True))
    status, info = status_after_boot("host", "tcp", flash)
    assert (status.storage, status.boots, status.activations) == (StorageState.LOADED, 8, 1)
    assert info.configured and info.active_crc32 == crc_of(VALUES)
    assert flash.read_bytes() == record(VALUES, boots=8, activations=1)


def test_the_count_of_activations_is_read_from_the_record(tmp_path):
    flash = tmp_path / "flash.bin"
    flash.write_bytes(record(VALUES, boots=2, activations=41))
    status, _ = status_after_boot("host", "tcp", flash)
    assert (status.storage, status.activations) == (StorageState.LOADED, 41)


def test_a_storage_that_cannot_be_written_says_so_and_is_tried_again(tmp_path):
    flash = tmp_path / "flash.bin"
    blocker = tmp_path / "flash.bin.tmp"
    blocker.mkdir()  # the write's temporary file cannot be created
    with start_emulator("host", "tcp", storage=flash) as emu, DeviceClient(emu.url) as dev:
        assert dev.status().storage == StorageState.WRITE_FAILED
        assert dev.push(VALUES).committed  # active, in RAM: STATUS says it is not stored
        assert dev.status().storage == StorageState.WRITE_FAILED
        blocker.rmdir()
        assert dev.push(VALUES).committed  # the same set again: stored this time
        assert dev.status().storage == StorageState.STORED
    status, info = status_after_boot("host", "tcp", flash)
    assert status.storage == StorageState.LOADED and info.active_crc32 == crc_of(VALUES)


def test_without_storage_the_unit_keeps_nothing_and_says_so():
    with start_emulator("host", "tcp") as emu, DeviceClient(emu.url) as dev:
        status = dev.status()
    assert (status.storage, status.boots) == (StorageState.NONE, 0)


def test_a_storage_folder_that_does_not_exist_is_refused(tmp_path):
    with pytest.raises(EmulatorError, match=r"storage: the folder .* does not exist"):
        start_emulator("host", "tcp", storage=tmp_path / "missing" / "flash.bin")
