"""Pairing: the key and the access point are set over the USB link only and kept in
the unit's NVS (a file on the host build); on the network link a paired unit takes
COMMIT and START only signed with the key and this session's nonce, and a replayed
request is refused. The HMAC is the firmware's own SHA-256, checked here against
Python's hmac by every signed request the unit accepts."""

from __future__ import annotations

import contextlib
import os
import socket
import subprocess
import sys
import threading
import time

import pytest

from device import protocol
from device.client import (
    DeviceClient,
    DeviceRefused,
    PairingRefused,
    StagedSetDiffers,
    Unauthentic,
)
from device.emulator import EmulatorError, start_emulator
from device.pairing import KeyFileError, new_key_file, read_key_file
from device.params import parameters_for
from device.spec import (
    MAC_BYTES,
    PARAMETERS,
    MsgType,
    Nak,
    PairStatus,
    block_bytes,
    block_crc32,
    key_id,
    request_mac,
)
from sim import FlightConfig

from .test_sessions import frames_in

CONFIG = parameters_for(FlightConfig(pitch_rad=0.7, wind_mps=6.0))
KEY = bytes(range(1, 33))
MASS = next(p.index for p in PARAMETERS if p.name == "mass_kg")
OTHER_KEY = bytes(range(2, 34))


@pytest.fixture
def paired_record(tmp_path):
    """A pairing record written as a user would: PAIR and WIFI over the USB link."""
    record = tmp_path / "nvs.bin"
    with start_emulator("host", "pty", pairing=record) as usb, DeviceClient(usb.url) as dev:
        assert dev.pair(KEY) == key_id(KEY)
        dev.set_wifi("OCS field 1", "correct horse battery")
        status = dev.status()
        assert status.paired and status.wifi_set and status.key_id == key_id(KEY)
    return record


def test_pairing_is_kept_across_a_restart_and_refused_values_change_nothing(paired_record):
    with start_emulator("host", "pty", pairing=paired_record) as usb, DeviceClient(usb.url) as dev:
        status = dev.status()
        assert status.paired and status.key_id == key_id(KEY) and status.wifi_set
        refused_by_the_unit = [
            ("", "long enough"),
            ("OCS", "short"),
            ("OCS", "tab\there ok"),
            ("OCS", "é" * 10),
            ("OCS", "x" * 64),
        ]
        for ssid, password in refused_by_the_unit:
            with pytest.raises(PairingRefused) as refused:
                dev.set_wifi(ssid, password)
            assert refused.value.status == PairStatus.BAD_VALUE
        with pytest.raises(ValueError, match="33 bytes do not fit"):
            dev.set_wifi("x" * 33, "long enough")  # never cut short on the way
        with pytest.raises(PairingRefused, match="all-zero key"):
            dev.pair(bytes(32))
        assert dev.status().key_id == key_id(KEY)  # the key it had


def test_a_unit_without_nvs_says_it_cannot_keep_a_key():
    with start_emulator("host", "pty") as usb, DeviceClient(usb.url) as dev:
        with pytest.raises(PairingRefused, match="nowhere to keep it"):
            dev.pair(KEY)
        assert not dev.status().paired


def test_a_paired_unit_on_the_network_commits_only_for_the_key(paired_record):
    with start_emulator("host", "tcp", pairing=paired_record) as wifi:
        with DeviceClient(wifi.url, timeout_s=1.0) as stranger:
            with pytest.raises(DeviceRefused, match="not signed with its key") as refused:
                stranger.push(CONFIG)
            assert refused.value.reason == Nak.UNAUTHENTICATED
            with pytest.raises(DeviceRefused, match="USB serial port only"):
                stranger.pair(OTHER_KEY)  # and nobody re-keys it over WiFi
            assert not stranger.hello().configured
        # Another key: the unit's session answer is not signed with it (nor would its
        # commit be taken).
        with pytest.raises(Unauthentic, match=r"answer.* to SESSION were not signed"):
            DeviceClient(wifi.url, timeout_s=0.2, retries=1, key=OTHER_KEY)
        with DeviceClient(wifi.url, timeout_s=1.0, key=KEY) as paired:
            assert paired.push(CONFIG).committed
            stream = paired.stream_reference()
            samples = list(stream)
            assert samples and stream.end.landing_range_m > 0
            status = paired.status()
            assert status.auth_refused == 1 and status.paired  # the stranger's push
        with (
            DeviceClient(wifi.url, timeout_s=1.0) as stranger,
            pytest.raises(DeviceRefused, match="not signed"),
        ):
            next(iter(stranger.stream_reference()))


def _signed(msg_type, request_id, key, nonce, counter, block=b"", **fields):
    fields = {**fields, "counter": counter, "mac": bytes(MAC_BYTES)}
    body = protocol.body_bytes(msg_type, **fields)[:-MAC_BYTES]
    fields["mac"] = request_mac(key, nonce, msg_type, body, block)
    return b"\x00" + protocol.encode(msg_type, request_id, **fields)


def _session(url):
    """A raw connection holding the unit, and its session's nonce (asked again while
    the unit answers busy: the connection before may not be seen gone yet)."""
    host, port = url.removeprefix("socket://").split(":")
    give_up = time.monotonic() + 5.0
    while True:
        sock = socket.create_connection((host, int(port)), timeout=1.0)
        sock.sendall(b"\x00" + protocol.encode(MsgType.SESSION, 1, host_nonce=bytes(16)))
        replies = [
            m
            for m in frames_in(sock, 0.5, until=MsgType.SESSION_REPLY)
            if m.type == MsgType.SESSION_REPLY
        ]
        if replies:
            return sock, replies[0].nonce
        sock.close()
        assert time.monotonic() < give_up, f"no session on {url}"
        time.sleep(0.1)


def _answer(sock, request_id, seconds=1.0):
    return [m for m in frames_in(sock, seconds) if m.request_id == request_id]


@pytest.mark.slow
def test_a_replayed_request_is_refused(paired_record):
    with start_emulator("host", "tcp", pairing=paired_record) as wifi:
        sock, nonce = _session(wifi.url)  # nothing committed: the defaults are staged
        with sock:
            defaults = [p.default for p in PARAMETERS]  # what a new session stages
            crc, block = block_crc32(defaults), block_bytes(defaults)
            unsigned_block = _signed(MsgType.COMMIT, 6, KEY, nonce, 4, staged_crc32=crc)
            sock.sendall(unsigned_block)  # the MAC must cover the staged values too
            (nak,) = _answer(sock, 6)
            assert nak.type == MsgType.NAK and nak.reason == Nak.UNAUTHENTICATED
            # The host signs the set it means; someone else staged another one with the
            # same CRC32 (a CRC is forged in four bytes): the signature does not cover it.
            meant = block_bytes([CONFIG[p.name] for p in PARAMETERS])
            forged = _signed(MsgType.COMMIT, 8, KEY, nonce, 5, meant, staged_crc32=crc)
            sock.sendall(forged)
            (nak,) = _answer(sock, 8)
            assert nak.type == MsgType.NAK and nak.reason == Nak.UNAUTHENTICATED
            commit = _signed(MsgType.COMMIT, 7, KEY, nonce, 6, block, staged_crc32=crc)
            sock.sendall(commit)
            deadline = time.monotonic() + 20
            answers = []
            while time.monotonic() < deadline and not any(
                m.type == MsgType.COMMIT_REPLY and m.status == 0 for m in answers
            ):
                answers += _answer(sock, 7, 0.5)
            assert any(m.type == MsgType.COMMIT_REPLY and m.status == 0 for m in answers)
            sock.sendall(commit)  # the same bytes again: its counter is not above 6
            (nak,) = _answer(sock, 7)
            assert nak.type == MsgType.NAK and nak.reason == Nak.UNAUTHENTICATED
            start = _signed(MsgType.START, 9, KEY, nonce, 6, mode=1)  # a counter used
            sock.sendall(start)
            (nak,) = _answer(sock, 9)
            assert nak.type == MsgType.NAK and nak.reason == Nak.UNAUTHENTICATED
        sock, _ = _session(wifi.url)  # another session: the old nonce signs nothing
        with sock:
            sock.sendall(commit)
            (nak,) = _answer(sock, 7)
            assert nak.type == MsgType.NAK and nak.reason == Nak.UNAUTHENTICATED


def test_nonces_differ_between_sessions(paired_record):
    with start_emulator("host", "tcp", pairing=paired_record) as wifi:
        nonces = set()
        for _ in range(5):
            sock, nonce = _session(wifi.url)
            sock.close()
            nonces.add(nonce)
            time.sleep(0.05)
        assert len(nonces) == 5 and all(len(n) == 16 for n in nonces)


def test_an_unpaired_network_unit_takes_unsigned_requests():
    # The host build without a record: the bench's default, and what the server embeds.
    with start_emulator("host", "tcp") as wifi, DeviceClient(wifi.url, timeout_s=1.0) as dev:
        assert dev.push(CONFIG).committed
        assert not dev.status().paired


def test_key_files(tmp_path):
    path = tmp_path / "unit.key"
    key = new_key_file(path)
    assert read_key_file(path) == key and len(key) == 32
    assert os.stat(path).st_mode & 0o777 == 0o600
    with pytest.raises(KeyFileError, match="exists already"):
        new_key_file(path)
    os.chmod(path, 0o644)
    with pytest.raises(KeyFileError, match="chmod 600"):
        read_key_file(path)
    for text in ("abc", "zz" * 32, "00" * 32, (key.hex() + "\n") * 2):
        path.write_text(text)
        os.chmod(path, 0o600)
        with pytest.raises(KeyFileError):
            read_key_file(path)
    with pytest.raises(KeyFileError, match="no such file"):
        read_key_file(tmp_path / "none.key")


def test_a_corrupt_pairing_record_stops_the_host_build(paired_record):
    """Not silently unpaired: an unpaired network unit takes unsigned commits."""
    data = bytearray(paired_record.read_bytes())
    data[10] ^= 1
    paired_record.write_bytes(bytes(data))
    with pytest.raises(EmulatorError, match="not a pairing record"):
        start_emulator("host", "tcp", pairing=paired_record)


def test_a_missing_pairing_record_stops_a_network_unit(tmp_path):
    """A typo in the path must not mean no authentication."""
    with pytest.raises(
        EmulatorError,
        match=r"no-such\.bin: No such file or directory: a "
        "network unit needs its pairing record",
    ):
        start_emulator("host", "tcp", pairing=tmp_path / "no-such.bin")


def test_over_usb_a_missing_record_is_an_empty_store_that_pair_creates(tmp_path):
    record = tmp_path / "nvs.bin"
    proc = subprocess.Popen(
        [sys.executable, "-m", "app.cli", "device", "emulate", "--pairing", str(record)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        url = proc.stdout.readline().strip()
        with DeviceClient(url) as dev:
            assert not dev.status().paired
            dev.pair(KEY)
        assert record.exists()
    finally:
        proc.terminate()
        _, err = proc.communicate(timeout=30)
    assert err == (
        f"ocsbench device emulate: --pairing {record}: no pairing record yet: an "
        "empty NVS (`ocsbench device pair` writes it)\n"
    )


@contextlib.contextmanager
def altering_proxy(unit_url, alter):
    """A peer between host and unit (who knows the WiFi password can be one): it passes
    every frame on, and `alter(msg)` may change its fields first, either way (the
    frame is then re-encoded with a valid CRC: only a signature can tell)."""
    host, port = unit_url.removeprefix("socket://").split(":")
    listener = socket.create_server(("127.0.0.1", 0))
    stop = threading.Event()

    def pump(src, dst, rewrite):
        reader = protocol.FrameReader()
        try:
            while not stop.is_set() and (data := src.recv(4096)):
                if not rewrite:
                    dst.sendall(data)
                    continue
                for raw in reader.feed(data):
                    msg = protocol.decode(raw)
                    fields = alter(msg) or msg.fields
                    dst.sendall(protocol.encode(msg.type, msg.request_id, **fields))
        except OSError:
            pass
        finally:  # one side gone: so is the other, as a real path would
            for sock in (src, dst):
                with contextlib.suppress(OSError):
                    sock.shutdown(socket.SHUT_RDWR)

    def serve():  # every connection (a client asked busy reconnects)
        listener.settimeout(0.1)
        opened = []
        while not stop.is_set():
            try:
                client, _ = listener.accept()
            except TimeoutError:
                continue
            except OSError:
                break
            unit = socket.create_connection((host, int(port)))
            opened += [client, unit]
            for src, dst, rewrite in ((client, unit, True), (unit, client, True)):
                threading.Thread(target=pump, args=(src, dst, rewrite), daemon=True).start()
        for sock in opened:
            sock.close()

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    try:
        yield f"socket://127.0.0.1:{listener.getsockname()[1]}"
    finally:
        stop.set()
        listener.close()
        thread.join(timeout=5)


def _altered_sample(msg):
    if msg.type == MsgType.SAMPLE and msg.seq == 100:
        return {**msg.fields, "f_m": msg.f_m + 1.0}
    return None


def _staged_otherwise(msg):
    """40 kg staged where the host sent its mass, and the read-back made to match."""
    if msg.type in (MsgType.PARAM_SET, MsgType.PARAM_VALUE) and msg.index == MASS:
        return {**msg.fields, "value": 40.0 if msg.type == MsgType.PARAM_SET else CONFIG["mass_kg"]}
    return None


def test_a_set_changed_on_the_way_is_refused_with_its_real_reason(paired_record):
    with start_emulator("host", "tcp", pairing=paired_record) as wifi:
        with (
            altering_proxy(wifi.url, _staged_otherwise) as url,
            DeviceClient(url, timeout_s=1.0, key=KEY) as dev,
            pytest.raises(StagedSetDiffers, match="the set the unit staged is not the one"),
        ):
            dev.push(CONFIG)  # every read-back exact, as altered
        with DeviceClient(wifi.url, timeout_s=1.0, key=KEY) as dev:
            assert not dev.hello().configured  # nothing was activated


def _altered_status(msg):
    if msg.type == MsgType.STATUS_REPLY:
        return {**msg.fields, "boots": msg.boots + 1}
    return None


@pytest.mark.slow
def test_replies_altered_on_the_way_are_refused(paired_record):
    """The unit signs its replies: a changed sample fails the stream's END, a changed
    STATUS is never taken (the client waits for a signed one, then says why)."""
    with start_emulator("host", "tcp", pairing=paired_record) as wifi:
        with DeviceClient(wifi.url, timeout_s=1.0, key=KEY) as dev:
            assert dev.push(CONFIG).committed
        with (
            altering_proxy(wifi.url, _altered_sample) as url,
            DeviceClient(url, key=KEY) as dev,
            pytest.raises(Unauthentic, match="samples were altered"),
        ):
            list(dev.stream_reference())
        with altering_proxy(wifi.url, _altered_status) as url:
            dev = DeviceClient(url, timeout_s=0.5, retries=2, key=KEY)
            with dev, pytest.raises(Unauthentic, match=r"answer.*to STATUS were not signed"):
                dev.status()
        with altering_proxy(wifi.url, lambda msg: None) as url, DeviceClient(url, key=KEY) as dev:
            assert list(dev.stream_reference())  # the same path, nothing changed: taken
            assert dev.status().paired
