"""Sessions and the unit's guards on every build that runs here: a departed host's
half frame and running stream never reach the next one, a stalled reader loses its
stream and the unit serves what comes next, a second TCP connection is answered
busy, an idle one is closed, and sets that cannot fly never become active."""

from __future__ import annotations

import contextlib
import hashlib
import hmac
import itertools
import json
import re
import socket
import subprocess
import sys
import threading
import time

import pytest
import serial

from device import protocol
from device.client import DeviceBusy, DeviceClient, DeviceError, FlightFailed, RefusedValue
from device.emulator import FIRMWARE, start_emulator
from device.params import crc_of, parameters_for
from device.protocol import UNSIGNED
from device.spec import IDLE_TIMEOUT_S, WRITE_TIMEOUT_S, MsgType, ParamStatus, StartMode, UnitState
from sim import FlightConfig
from tests.reference_samples import rm_samples

# Deadlines, stalled readers and bounded waits: one at a time (`make test-stress`).
pytestmark = pytest.mark.timing

CONFIG = parameters_for(FlightConfig(pitch_rad=0.7, wind_mps=6.0))
LONG = parameters_for(FlightConfig(), sample_period_s=0.001)  # 59,225 samples


def push(url: str, values=CONFIG) -> None:
    with DeviceClient(url, timeout_s=1.0) as dev:
        assert dev.push(values).committed


def raw_session(url: str, rcvbuf: int | None = None) -> socket.socket:
    """A raw TCP connection that holds the unit: SESSION answered. As the client
    does, it asks again on a new connection while the unit answers busy (the host
    that just hung up, `push` above, may not be gone yet)."""
    host, port = url.removeprefix("socket://").split(":")
    give_up = time.monotonic() + 5.0
    while True:
        sock = socket.socket()
        if rcvbuf is not None:
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, rcvbuf)
        sock.settimeout(1.0)
        sock.connect((host, int(port)))
        sock.sendall(b"\x00" + protocol.encode(MsgType.SESSION, 1, host_nonce=bytes(16)))
        reply = frames_in(sock, 0.5, until=MsgType.SESSION_REPLY)
        if any(m.type == MsgType.SESSION_REPLY for m in reply):
            return sock
        sock.close()
        assert time.monotonic() < give_up, f"no session on {url}: {reply}"
        time.sleep(0.1)


def frames_in(
    sock: socket.socket, seconds: float, until: MsgType | None = None
) -> list[protocol.Message]:
    """What arrives within `seconds` (or up to the first `until` frame)."""
    reader, out, end = protocol.FrameReader(), [], time.monotonic() + seconds
    while time.monotonic() < end:
        try:
            data = sock.recv(65536)
        except TimeoutError:
            break
        if not data:
            break
        out += [protocol.decode(f) for f in reader.feed(data)]
        if until is not None and any(m.type == until for m in out):
            break
    return out


def test_the_firmware_guards():
    """The RM's guard and COMMIT's flight check on sets no host can stage, sets known
    by their values (one forged under the active or a refused CRC32 is flown), a link
    that stops taking bytes, and the TCP sessions (ocs/link.h, the ESP32's too) on
    in-memory connections and a simulated clock, and the Due's flash ring on RAM
    pages (torn and refused writes), driven directly (firmware/tests/guards.cpp)."""
    build = subprocess.run(
        ["make", "-C", str(FIRMWARE), "--no-print-directory", "guards"],
        capture_output=True,
        text=True,
    )
    assert build.returncode == 0, build.stderr
    run = subprocess.run(
        [str(FIRMWARE / "build" / "tests" / "guards")], capture_output=True, text=True, timeout=60
    )
    assert run.returncode == 0, run.stdout + run.stderr
    for check in (
        "rm_too_long steps=100000 t=1000.00",
        "rm_not_finite",
        "commit_refuses_the_runaway_set",
        "commit_refuses_a_flight_that_is_not_finite",
        "commit_refuses_a_subnormal_value",
        "stream_ends_too_long",
        "a_stalled_link_drops_the_stream",
        "a_set_under_the_active_crc32_is_activated",
        "a_set_under_a_refused_crc32_is_flown",
        "a_guest_that_does_not_read_is_closed_and_the_holder_streams_on",
        "a_guest_session_is_answered_busy",
        "a_guest_succeeds_a_holder_that_left",
        "an_idle_holder_is_closed",
        "a_holder_that_does_not_read_loses_its_session",
        "a_reset_holder_is_closed_without_a_wait",
        "the_page_ring_keeps_the_newest_whole_record",
        "the_setup_link_pairs_and_nothing_else",
    ):
        assert f"ok {check}" in run.stdout, run.stdout
    # The firmware's SHA-256 and HMAC (the pairing's) against Python's.
    lines = dict(line.rsplit(" ", 1) for line in run.stdout.splitlines() if " " in line)
    data = bytes((i * 7 + 1) & 0xFF for i in range(100))
    for n in (0, 55, 56, 63, 64, 65, 100):
        assert lines[f"sha256 {n}"] == hashlib.sha256(data[:n]).hexdigest(), n
    message = b"what do ya want for nothing?"
    assert lines["hmac short"] == hmac.new(b"Jefe", message, hashlib.sha256).hexdigest()
    assert lines["hmac long"] == hmac.new(b"\xaa" * 131, message, hashlib.sha256).hexdigest()


@pytest.mark.parametrize("target", ["host", "qemu"])
def test_a_reconnect_after_a_half_frame_and_a_running_stream_starts_clean(target):
    """The finding on QEMU (and by its code the Due): a paced stream and half a frame
    left by a departed host reached the next one, and push failed 'busy'."""
    with start_emulator(target, "tcp") as emu:
        push(emu.url)
        departed = raw_session(emu.url)
        departed.sendall(protocol.encode(MsgType.START, 2, mode=int(StartMode.PACED), **UNSIGNED))
        got = frames_in(departed, 0.5)
        assert any(m.type == MsgType.SAMPLE for m in got), "the paced stream ran"
        half = protocol.encode(MsgType.PARAM_SET, 3, index=0, value=1.0)
        departed.sendall(half[: len(half) // 2])  # and leaves mid-frame
        departed.close()
        with DeviceClient(emu.url, timeout_s=1.0) as dev:
            assert dev.session.was_streaming or target == "host"  # TCP ends it at close
            assert dev.status().state == UnitState.IDLE
            new = parameters_for(FlightConfig(pitch_rad=0.5, wind_mps=3.0))
            assert dev.push(new).committed  # not "busy", not a mixed frame
            samples = list(dev.stream_reference())
            assert samples[0].seq == 0 and dev.hello().active_crc32 == crc_of(new)


def test_a_serial_reconnect_stops_a_stream_and_clears_a_half_frame():
    """A serial line has no connections: the SESSION (with its leading delimiter)
    does it. Two programs on the same pty, one after the other."""
    with start_emulator("host", "pty") as emu:
        push(emu.url)
        departed = serial.Serial(emu.url, 115200, timeout=0.5)
        departed.write(b"\x00" + protocol.encode(MsgType.SESSION, 1, host_nonce=bytes(16)))
        departed.write(protocol.encode(MsgType.START, 2, mode=int(StartMode.PACED), **UNSIGNED))
        time.sleep(0.2)
        half = protocol.encode(MsgType.PARAM_SET, 3, index=0, value=1.0)
        departed.write(half[: len(half) // 2])
        departed.close()
        with DeviceClient(emu.url, timeout_s=1.0) as dev:
            assert dev.session.was_streaming and dev.session.stopped_samples > 0
            assert dev.get("pitch_rad") == CONFIG["pitch_rad"]  # staged = active again
            assert dev.push(parameters_for(FlightConfig(pitch_rad=0.5))).committed


@pytest.mark.slow
def test_a_stalled_tcp_reader_loses_its_stream_and_does_not_block_the_unit():
    """The finding on the host build: with a reader that stopped reading, another
    client's HELLO was answered after 15.8 s."""
    with start_emulator("host", "tcp") as emu:
        push(emu.url, LONG)
        stalled = raw_session(emu.url, rcvbuf=4096)  # its buffer fills at once
        stalled.sendall(
            b"\x00" + protocol.encode(MsgType.START, 2, mode=int(StartMode.FAST), **UNSIGNED)
        )
        time.sleep(0.3)  # and never reads
        start = time.monotonic()
        with DeviceClient(emu.url, session=False, timeout_s=0.5, retries=5) as reader:
            info = reader.hello()  # a guest's read, while the holder is stalled
        answered = time.monotonic() - start
        time.sleep(WRITE_TIMEOUT_S + 0.5)
        stalled.close()
        with DeviceClient(emu.url, timeout_s=1.0) as dev:
            status = dev.status()
    assert info.configured
    assert answered < WRITE_TIMEOUT_S + 1.0, f"a read waited {answered:.1f} s"
    assert status.streams_dropped == 1 and status.frames_lost >= 1


def test_a_session_after_a_stalled_serial_reader_is_served_at_once():
    """On a serial line the next program shares the port's queue: it drops what the
    stalled one left unread, and its SESSION ends the stream (or finds it dropped,
    counted, when the queue had been full for a whole WRITE_TIMEOUT_S)."""
    with start_emulator("host", "pty") as emu:
        push(emu.url, LONG)
        stalled = DeviceClient(emu.url, timeout_s=1.0)
        stalled.stream_reference(StartMode.FAST)  # and never reads: the pty fills
        time.sleep(WRITE_TIMEOUT_S + 1.0)
        start = time.monotonic()
        with DeviceClient(emu.url, timeout_s=0.3, retries=9) as dev:  # 3 s budget
            answered = time.monotonic() - start
            status = dev.status()
        stalled.close()
    assert answered < WRITE_TIMEOUT_S + 1.5, f"the next session waited {answered:.1f} s"
    assert (status.streams_dropped, dev.session.was_streaming) in ((1, False), (0, True))
    assert status.state == UnitState.IDLE


def test_a_guest_that_stops_reading_does_not_stall_the_holders_stream():
    """A second connection that sends HELLOs and never reads its answers: closed at
    its first answer that does not fit, never waited on; the paced stream goes on."""
    with start_emulator("host", "tcp") as emu:
        push(emu.url)
        with DeviceClient(emu.url, timeout_s=1.0) as holder:
            stream = holder.stream_reference(StartMode.PACED)
            guest = socket.socket()
            guest.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1024)
            host, port = emu.url.removeprefix("socket://").split(":")
            guest.connect((host, int(port)))
            hellos = b"".join(b"\x00" + protocol.encode(MsgType.HELLO, i) for i in range(1, 2000))
            guest.settimeout(2.0)
            with contextlib.suppress(OSError):  # closed by the unit: the point
                guest.sendall(hellos)
            arrivals, end = [], time.monotonic() + 1.5
            while time.monotonic() < end:
                if got := stream.poll(limit=1000):
                    arrivals.append((time.monotonic(), got[-1].seq))
                time.sleep(0.01)
            holder.stop()
            guest.close()
    gaps = [b[0] - a[0] for a, b in itertools.pairwise(arrivals)]
    assert arrivals and max(gaps, default=0) < 0.5, f"the stream paused {max(gaps):.2f} s"
    assert arrivals[-1][1] - arrivals[0][1] > 100  # ~150 samples of 10 ms in 1.5 s


@pytest.mark.slow
def test_a_host_that_reads_slowly_but_steadily_keeps_its_stream():
    """A lockstep HIL run reads a fast stream one sample per loop step: on a loaded
    machine about 1 ms a sample. That is not a stalled reader (CI failed on it once,
    when the host TCP build still had loopback's 64 KB segments)."""
    with start_emulator("host", "tcp") as emu, DeviceClient(emu.url, timeout_s=1.0) as dev:
        dev.push(parameters_for(FlightConfig()))
        samples = 0
        for _ in dev.stream_reference(StartMode.FAST):
            samples += 1
            busy_until = time.perf_counter() + 0.001
            while time.perf_counter() < busy_until:
                pass
        status = dev.status()
    assert samples == rm_samples() and status.streams_dropped == 0


def test_a_second_tcp_connection_is_answered_busy_and_may_read():
    with start_emulator("host", "tcp") as emu:
        push(emu.url)
        with DeviceClient(emu.url, timeout_s=1.0) as holder:
            stream = holder.stream_reference(StartMode.PACED)
            first = stream.poll()
            start = time.monotonic()
            with pytest.raises(DeviceBusy, match="in use by another connection"):
                DeviceClient(emu.url, timeout_s=0.2, retries=2)
            assert time.monotonic() - start < 5
            with DeviceClient(emu.url, session=False) as reader:  # reads change nothing
                assert reader.hello().active_crc32 == crc_of(CONFIG)
                assert reader.status().state == UnitState.STREAMING
            info = subprocess.run(
                [sys.executable, "-m", "app.cli", "device", "info", "--port", emu.url, "--json"],
                capture_output=True,
                text=True,
                timeout=60,
            )
            assert info.returncode == 0, info.stderr
            assert json.loads(info.stdout)["state"] == "streaming"
            time.sleep(0.2)
            later = stream.poll(limit=1000)
            holder.stop()
        assert first or later
        assert later and later[-1].seq > (first[-1].seq if first else 0), "it kept streaming"
        with DeviceClient(emu.url, timeout_s=1.0) as dev:  # the holder gone: served
            assert dev.status().busy_refused >= 1


def test_an_idle_tcp_connection_is_closed_and_frees_the_unit():
    """On real sockets with a 2 s timeout (the spec's is IDLE_TIMEOUT_S; the same
    code on a simulated clock with it: guards.cpp, an_idle_holder_is_closed)."""
    assert IDLE_TIMEOUT_S >= 30  # a host reading a stream's tail after END is not idle
    with start_emulator("host", "tcp", idle_timeout_s=2.0) as emu:
        idle = DeviceClient(emu.url, timeout_s=1.0)  # holds the unit, says nothing more
        time.sleep(3.0)
        with DeviceClient(emu.url, timeout_s=1.0) as dev:
            assert dev.hello().board == "host-tcp"
        with pytest.raises(DeviceError, match=r"link lost: closed by the unit"):
            idle.hello()
        idle.close()


@pytest.mark.parametrize("target,transport", [("host", "pty"), ("qemu", "tcp")])
def test_subnormal_values_are_refused_by_name(target, transport):
    with start_emulator(target, transport) as emu, DeviceClient(emu.url, timeout_s=1.0) as dev:
        for name, value in (("wind_mps[0]", 5e-324), ("launch_speed_mps", 5e-324)):
            with pytest.raises(
                RefusedValue, match=re.escape(name) + ": the unit refused 5e-324: not a"
            ):
                dev.set(name, value)
        with pytest.raises(RefusedValue) as refused:
            dev.set("thrust_n[3]", float("nan"))
        assert refused.value.status == ParamStatus.NOT_FINITE


def test_an_end_from_the_rms_guard_is_an_error_not_a_landing():
    """A peer (or a unit) whose END says the flight did not land: FlightFailed."""
    listener = socket.create_server(("127.0.0.1", 0))
    url = f"socket://127.0.0.1:{listener.getsockname()[1]}"

    def unit() -> None:
        conn, _ = listener.accept()
        reader = protocol.FrameReader()
        while True:
            data = conn.recv(4096)
            if not data:
                return
            for msg in map(protocol.decode, reader.feed(data)):
                if msg.type == MsgType.SESSION:
                    reply = {
                        "stopped_samples": 0,
                        "was_streaming": 0,
                        "sessions": 1,
                        "nonce": bytes(16),
                        "mac": bytes(16),
                    }
                    conn.sendall(protocol.encode(MsgType.SESSION_REPLY, msg.request_id, **reply))
                elif msg.type == MsgType.START:
                    conn.sendall(
                        protocol.encode(
                            MsgType.START_REPLY,
                            msg.request_id,
                            active_crc32=1,
                            sample_period_s=0.01,
                            mac=bytes(16),
                        )
                        + protocol.encode(
                            MsgType.SAMPLE,
                            msg.request_id,
                            seq=0,
                            t_s=0.0,
                            x_m=0.0,
                            y_m=0.0,
                            f_m=0.0,
                            dac_code=0,
                        )
                        + protocol.encode(
                            MsgType.END,
                            msg.request_id,
                            samples=1,
                            landing_time_s=0.0,
                            landing_range_m=0.0,
                            status=2,
                            mac=bytes(16),
                        )
                    )

    threading.Thread(target=unit, daemon=True).start()
    with (
        DeviceClient(url, timeout_s=1.0) as dev,
        pytest.raises(FlightFailed, match="had not landed after 1000 s"),
    ):
        list(dev.stream_reference())
    listener.close()
