"""The firmware parser under libFuzzer (ASan + UBSan), seeded with real frames."""

import subprocess

import pytest

from device import protocol
from device.emulator import FIRMWARE
from device.params import crc_of, parameters_for
from device.protocol import UNSIGNED
from device.spec import PARAMETERS, MsgType
from sim import FlightConfig

pytestmark = pytest.mark.firmware

RUNS = 100_000


def seed_corpus(directory):
    values = parameters_for(FlightConfig())
    session = [
        b"\x00" + protocol.encode(MsgType.SESSION, 1, host_nonce=bytes(16)),
        protocol.encode(MsgType.HELLO, 2),
    ]
    session += [
        protocol.encode(MsgType.PARAM_SET, 10 + p.index, index=p.index, value=values[p.name])
        for p in PARAMETERS
    ]
    session += [
        protocol.encode(MsgType.COMMIT, 40, staged_crc32=crc_of(values), **UNSIGNED),
        protocol.encode(MsgType.START, 41, mode=1, **UNSIGNED),
        protocol.encode(MsgType.PARAM_GET, 42, index=3),
        protocol.encode(MsgType.STOP, 43),
        protocol.encode(MsgType.STATUS, 44, nonce=bytes(16)),
    ]
    (directory / "session").write_bytes(b"".join(session))
    for i, frame in enumerate(session):
        (directory / f"frame{i}").write_bytes(frame)
    (directory / "garbage").write_bytes(bytes(range(256)) * 2)


def test_firmware_parser_survives_the_fuzzer(tmp_path):
    build = subprocess.run(
        ["make", "-C", str(FIRMWARE), "--no-print-directory", "fuzz-build"],
        capture_output=True,
        text=True,
    )
    assert build.returncode == 0, build.stderr
    corpus = tmp_path / "corpus"
    corpus.mkdir()
    seed_corpus(corpus)
    run = subprocess.run(
        [
            str(FIRMWARE / "build" / "fuzz" / "fuzz_device"),
            f"-runs={RUNS}",
            "-max_len=1024",
            "-timeout=5",
            "-seed=1",
            str(corpus),
        ],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert run.returncode == 0, run.stderr[-4000:]
    assert f"Done {RUNS} runs" in run.stderr
