"""The real server for tests that need one: `app.live` (shared with the bench)."""

from app.live import free_port
from app.live import serve_in_thread as serve

__all__ = ["free_port", "serve"]
