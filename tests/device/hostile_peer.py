"""A hostile TCP peer, run as its own process by the hostile-peer tests:

    python -m tests.device.hostile_peer random|foreign [REQUEST ...]

prints its port, accepts one client, answers the named requests (SESSION, START)
in order as a unit would, then floods random bytes or valid SAMPLE frames for a
request id no client uses, until the client leaves or FLOOD_S have passed.
"""

from __future__ import annotations

import random
import socket
import sys
import time

from device import protocol
from device.spec import MsgType

FLOOD_S = 30.0  # the longest it floods (then it hangs up): a hang guard for the tests

REPLIES = {
    MsgType.SESSION: (
        MsgType.SESSION_REPLY,
        {
            "stopped_samples": 0,
            "was_streaming": 0,
            "sessions": 1,
            "nonce": bytes(16),
            "mac": bytes(16),
        },
    ),
    MsgType.START: (
        MsgType.START_REPLY,
        {"active_crc32": 1, "sample_period_s": 0.01, "mac": bytes(16)},
    ),
}


def random_bytes(rng: random.Random, _n: int) -> bytes:
    return rng.randbytes(4096)


def foreign_samples(_rng: random.Random, n: int) -> bytes:
    """Valid SAMPLE frames for request id 0, which a client never sends."""
    return b"".join(
        protocol.encode(
            MsgType.SAMPLE, 0, seq=n + i, t_s=0.01 * i, x_m=1.0, y_m=2.0, f_m=3.0, dac_code=1
        )
        for i in range(64)
    )


def main(argv: list[str]) -> int:
    chunk = {"random": random_bytes, "foreign": foreign_samples}[argv[0]]
    pending = [MsgType[name] for name in argv[1:]]
    listener = socket.create_server(("127.0.0.1", 0))
    print(listener.getsockname()[1], flush=True)
    listener.settimeout(FLOOD_S)
    conn, _ = listener.accept()
    conn.settimeout(FLOOD_S)
    end = time.monotonic() + FLOOD_S
    reader = protocol.FrameReader()
    while pending and time.monotonic() < end:
        data = conn.recv(4096)
        if not data:
            return 0
        for msg in map(protocol.decode, reader.feed(data)):
            if pending and msg.type == pending[0]:
                reply, fields = REPLIES[pending.pop(0)]
                conn.sendall(protocol.encode(reply, msg.request_id, **fields))
    rng, n = random.Random(7), 0
    try:
        while time.monotonic() < end:
            conn.sendall(chunk(rng, n))
            n += 64
    except OSError:
        pass  # the client left
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
