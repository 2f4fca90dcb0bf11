"""The client against peers that flood, lie or answer on ports with no descriptor:
it keeps its deadline whatever arrives, and uses only pyserial's public API."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from contextlib import contextmanager

import pytest
import serial

from device import protocol
from device.client import DeviceClient, DeviceError, DeviceTimeout
from device.emulator import start_emulator
from device.params import parameters_for
from device.spec import MsgType
from device.trace import Trace
from sim import FlightConfig
from tests.device.hostile_peer import FLOOD_S

# Deadlines, stalled readers and bounded waits: one at a time (`make test-stress`).
pytestmark = pytest.mark.timing

BUDGET_S = 1.5  # a request's deadline below: 5 tries of 0.3 s
GUARD_S = BUDGET_S + 1.5  # what it may take on a loaded machine (a read slice is 20 ms)


@contextmanager
def flooding_peer(kind: str, answer: tuple[MsgType, ...] = ()):
    """A peer in its own process (so that it competes for the CPU, not for this
    interpreter's lock) that answers `answer`, in order, then floods `kind`."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "tests.device.hostile_peer", kind, *(m.name for m in answer)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        port = int(proc.stdout.readline())
        yield f"socket://127.0.0.1:{port}"
    finally:
        proc.terminate()
        _, err = proc.communicate(timeout=FLOOD_S + 5)
    assert proc.returncode in (0, -signal.SIGTERM), f"the peer failed: {err}"


@pytest.mark.parametrize("chunk", ["random", "foreign"])
def test_opening_a_session_keeps_its_deadline_while_a_peer_floods(chunk):
    with flooding_peer(chunk) as url:
        start = time.monotonic()
        with pytest.raises(DeviceTimeout, match=r"no answer to SESSION within 1\.5 s"):
            DeviceClient(url, timeout_s=0.3, retries=4)
        elapsed = time.monotonic() - start
    assert elapsed < GUARD_S, f"the 1.5 s budget took {elapsed:.1f} s"


@pytest.mark.parametrize("chunk", ["random", "foreign"])
def test_a_request_keeps_its_deadline_while_a_peer_floods(chunk):
    with (
        flooding_peer(chunk, answer=(MsgType.SESSION,)) as url,
        DeviceClient(url, timeout_s=0.3, retries=4) as dev,
    ):
        start = time.monotonic()
        with pytest.raises(DeviceTimeout, match=r"no answer to HELLO within 1\.5 s"):
            dev.hello()
        elapsed = time.monotonic() - start
    assert elapsed < GUARD_S, f"the 1.5 s budget took {elapsed:.1f} s"


def test_a_stream_stalls_out_while_a_peer_floods_other_frames():
    """Frames of no interest do not count as the stream's samples arriving."""
    with (
        flooding_peer("foreign", answer=(MsgType.SESSION, MsgType.START)) as url,
        DeviceClient(url, timeout_s=1.0) as dev,
    ):
        stream = dev.stream_reference(sample_timeout_s=0.5)
        start = time.monotonic()
        with pytest.raises(DeviceTimeout, match="stalled after 0 samples"):
            list(stream)
        assert time.monotonic() - start < GUARD_S
        assert stream.poll() == []  # a poll returns, with nothing of this stream


def test_the_command_line_gives_up_on_a_flooding_peer_with_one_line():
    # The command's own start-up (the interpreter, its imports), measured here under the
    # same load: the deadline is what comes on top of it.
    start = time.monotonic()
    subprocess.run([sys.executable, "-c", "import app.cli"], check=True, timeout=FLOOD_S)
    startup = time.monotonic() - start
    with flooding_peer("random") as url:
        start = time.monotonic()
        proc = subprocess.run(
            [sys.executable, "-m", "app.cli", "device", "info", "--port", url],
            capture_output=True,
            text=True,
            timeout=FLOOD_S,
        )
        elapsed = time.monotonic() - start
    assert proc.returncode != 0
    assert "no answer to HELLO" in proc.stderr and "Traceback" not in proc.stderr
    assert elapsed - startup < GUARD_S + 1, f"{elapsed:.1f} s, of which start-up {startup:.1f} s"


class PublicApiPort:
    """A pyserial port seen only through its documented API, as on Windows: no
    fileno(), no private attributes. Any other attribute is missing, and noted."""

    API = frozenset(
        {
            "timeout",
            "write_timeout",
            "in_waiting",
            "read",
            "write",
            "flush",
            "reset_input_buffer",
            "close",
        }
    )

    def __init__(self, port: serial.Serial) -> None:
        object.__setattr__(self, "_wrapped", port)
        object.__setattr__(self, "misused", [])

    def __getattribute__(self, name):
        if name.startswith("__") or name in ("API", "misused"):
            return object.__getattribute__(self, name)
        if name not in PublicApiPort.API:
            object.__getattribute__(self, "misused").append(name)
            raise AttributeError(name)
        return getattr(object.__getattribute__(self, "_wrapped"), name)

    def __setattr__(self, name, value):
        if name not in PublicApiPort.API:
            object.__getattribute__(self, "misused").append(name)
            raise AttributeError(name)
        setattr(object.__getattribute__(self, "_wrapped"), name, value)


def test_the_client_works_on_a_port_without_a_descriptor():
    with start_emulator("host", "pty") as emu:
        port = PublicApiPort(serial.Serial(emu.url, 115200, timeout=0))
        with DeviceClient(emu.url, port=port) as dev:
            assert dev.hello().board == "host-pty"
            result = dev.push(parameters_for(FlightConfig()))
            assert result.committed
            samples = list(dev.stream_reference())
            stream = dev.stream_reference()
            polled, end = [], time.monotonic() + 5.0
            while not polled and time.monotonic() < end:  # a poll on such a port too
                polled = stream.poll()
            dev.stop()
    assert samples[0].t_s == 0.0 and len(samples) > 100 and polled[0].seq == 0
    assert port.misused == []


def test_trace_writes_one_line_per_frame(tmp_path):
    trace = tmp_path / "trace.txt"
    with start_emulator("host", "tcp") as emu:
        proc = subprocess.run(
            [
                sys.executable,
                "-m",
                "app.cli",
                "device",
                "info",
                "--port",
                emu.url,
                "--trace",
                str(trace),
            ],
            capture_output=True,
            text=True,
            timeout=60,
        )
    assert proc.returncode == 0, proc.stderr
    lines = trace.read_text().splitlines()
    # `device info` only reads: HELLO and STATUS, no SESSION (it stops nothing)
    assert " > HELLO #1 " in lines[0] and " < HELLO_REPLY #1 " in lines[1]
    assert " > STATUS #2 " in lines[2] and " < STATUS_REPLY #2 " in lines[3]
    assert not any("SESSION" in line for line in lines)
    reply = next(line for line in lines if " < HELLO_REPLY #" in line)
    assert "board: 'host-tcp'" in reply
    stamp, _, rest = reply.partition(" ")
    float(stamp)
    hex_bytes = rest.split(" | ")[1].split()
    assert hex_bytes[-1] == "00" and all(len(b) == 2 for b in hex_bytes)
    assert lines[0].split(" | ")[1].startswith("00 ")  # a host frame leads with a delimiter
    assert protocol.decode(bytes.fromhex("".join(hex_bytes[:-1]))).type == MsgType.HELLO_REPLY


def test_a_trace_of_a_flood_is_bounded(tmp_path):
    out = tmp_path / "flood.txt"
    with (
        out.open("w") as f,
        flooding_peer("random") as url,
        pytest.raises(DeviceTimeout),
    ):
        DeviceClient(url, timeout_s=2.0, retries=0, trace=Trace(f, max_lines=50))
    lines = out.read_text().splitlines()
    assert len(lines) == 51 and lines[-1].endswith("trace stopped after 50 lines")
    assert "bad frame" in lines[1]


@pytest.mark.parametrize("url", ["socket://[:1]:7", "socket://host", "socket://h:99999"])
def test_a_malformed_socket_url_is_a_device_error_not_a_crash(url):
    with pytest.raises(DeviceError, match="expected socket://HOST:PORT"):
        DeviceClient(url, session=False)


class SpuriousEmptyPort(PublicApiPort):
    """A real pty port whose reads report pyserial's "ready but no data" `count` times
    at the `first`-th read: what a Linux pty does now and then under load."""

    def __init__(self, port: serial.Serial, first: int, count: int) -> None:
        super().__init__(port)
        object.__setattr__(self, "reads", 0)
        object.__setattr__(self, "window", range(first, first + count))

    def __getattribute__(self, name):
        if name == "read":

            def read(size: int = 1) -> bytes:
                n = object.__getattribute__(self, "reads")
                object.__setattr__(self, "reads", n + 1)
                if n in object.__getattribute__(self, "window"):
                    raise serial.SerialException(
                        "device reports readiness to read but returned no data (device "
                        "disconnected or multiple access on port?)"
                    )
                return object.__getattribute__(self, "_wrapped").read(size)

            return read
        if name in ("reads", "window"):
            return object.__getattribute__(self, name)
        return super().__getattribute__(name)


def test_a_pty_that_reports_an_empty_read_now_and_then_keeps_its_link():
    """Two such reads in a row are the pty's, not an unplugged unit: the push goes on;
    three in a row are a link lost, said as such."""
    with start_emulator("host", "pty") as emu:
        port = SpuriousEmptyPort(serial.Serial(emu.url, 115200, timeout=0), first=5, count=2)
        with DeviceClient(emu.url, port=port) as dev:
            assert dev.push(parameters_for(FlightConfig())).committed
        assert port.reads > 7
        lost = SpuriousEmptyPort(serial.Serial(emu.url, 115200, timeout=0), first=0, count=3)
        with (
            pytest.raises(DeviceError, match="link lost: device reports readiness"),
            DeviceClient(emu.url, port=lost) as dev,
        ):
            dev.hello()
