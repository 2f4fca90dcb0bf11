"""The server in a background thread on a loopback port: for the benchmarks and
the tests that need a real HTTP server (browser, schemathesis)."""

from __future__ import annotations

import socket
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import uvicorn

from .connections import server_config
from .main import create_app
from .settings import Settings


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@contextmanager
def serve_in_thread(database_path: Path, port: int | None = None, **settings) -> Iterator[str]:
    """Start on 127.0.0.1 (on `port`, or a free one) with its own database; yields
    the base URL. The same database and port again: the server restarted."""
    port = port or free_port()
    config = Settings(
        port=port, database_url=f"sqlite:///{database_path}", viser_port=free_port(), **settings
    )
    app = create_app(config)
    server = uvicorn.Server(server_config(app, config, "127.0.0.1", port, log_level="error"))
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    deadline = time.monotonic() + 20
    while not server.started:
        if time.monotonic() > deadline or not thread.is_alive():
            raise RuntimeError("the server did not start")
        time.sleep(0.05)
    try:
        yield f"http://127.0.0.1:{port}"
    finally:
        server.should_exit = True
        thread.join(timeout=10)
