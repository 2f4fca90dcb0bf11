import struct

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from device import protocol
from device.spec import MESSAGES, MsgType


@given(st.binary(max_size=600))
def test_cobs_round_trips_and_never_emits_a_zero(data):
    encoded = protocol.cobs_encode(data)
    assert 0 not in encoded
    assert protocol.cobs_decode(encoded) == data


def _example(kind):
    return {"u8": 0x0D, "u16": 0x0A03, "u32": 0x13110003, "f64": 1.5e-300,
            "str16": "host-pty", "str32": "OCS field", "str64": "a pass phrase",
            "b16": bytes(range(16)), "b32": bytes(range(1, 33))}[kind]  # fmt: skip


@pytest.mark.parametrize("msg_type", list(MESSAGES))
def test_every_message_round_trips(msg_type):
    fields = {name: _example(kind) for name, kind in MESSAGES[msg_type]}
    wire = protocol.encode(msg_type, 0xBEEF, **fields)
    assert wire.endswith(b"\x00") and 0 not in wire[:-1]
    msg = protocol.decode(wire[:-1])
    assert (msg.type, msg.request_id, msg.fields) == (msg_type, 0xBEEF, fields)


def test_a_flipped_bit_is_caught_by_the_crc():
    wire = bytearray(protocol.encode(MsgType.PARAM_SET, 1, index=0, value=0.7))
    frame = bytearray(protocol.cobs_decode(bytes(wire[:-1])))
    frame[5] ^= 0x04
    with pytest.raises(protocol.FrameError, match="CRC"):
        protocol.decode(protocol.cobs_encode(bytes(frame)))


@settings(max_examples=2_000)
@given(st.binary(max_size=80))
def test_arbitrary_bytes_never_decode_unless_they_are_a_valid_frame(data):
    try:
        msg = protocol.decode(data)
    except protocol.FrameError:
        return
    # Whatever decoded must be a frame whose CRC holds: re-encoding gives the same bytes.
    raw = protocol.cobs_decode(data)
    (crc,) = struct.unpack_from("<H", raw, len(raw) - 2)
    assert protocol.crc16(raw[:-2]) == crc
    assert protocol.encode(msg.type, msg.request_id, msg.version, **msg.fields)[:-1] == data


def test_frame_reader_splits_on_zero_in_any_chunking():
    a = protocol.encode(MsgType.HELLO, 1)
    b = protocol.encode(MsgType.PARAM_GET, 2, index=3)
    stream = a + b
    reader = protocol.FrameReader()
    frames = []
    for i in range(len(stream)):
        frames += reader.feed(stream[i : i + 1])
    assert [protocol.decode(f).request_id for f in frames] == [1, 2]
