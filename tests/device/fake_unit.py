"""A peer that speaks the frames but not the truth: `fake_unit(answer)` listens on
loopback and answers each request with `answer(message)` (bytes, or None for
silence), one connection after another, until the block ends."""

from __future__ import annotations

import contextlib
import socket
import threading
from collections.abc import Callable, Iterator

from device import protocol
from device.protocol import FrameReader

Answer = Callable[[protocol.Message], bytes | None]


def _serve(listener: socket.socket, answer: Answer) -> None:
    while True:
        try:
            conn, _ = listener.accept()
        except OSError:  # (closed: the test ended)
            return
        with conn:
            reader = FrameReader()
            try:
                while data := conn.recv(4096):
                    for raw in reader.feed(data):
                        if (reply := answer(protocol.decode(raw))) is not None:
                            conn.sendall(reply)
            except OSError:
                continue


@contextlib.contextmanager
def fake_unit(answer: Answer) -> Iterator[str]:
    """The peer's URL (socket://127.0.0.1:PORT) while the block runs."""
    listener = socket.create_server(("127.0.0.1", 0))
    thread = threading.Thread(target=_serve, args=(listener, answer), daemon=True)
    thread.start()
    try:
        yield f"socket://127.0.0.1:{listener.getsockname()[1]}"
    finally:
        with contextlib.suppress(OSError):
            listener.shutdown(socket.SHUT_RDWR)  # (wakes its accept(), which close() does not)
        listener.close()
        thread.join(timeout=5)
