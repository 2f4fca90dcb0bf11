"""Access on the local network: loopback needs no token; any other bind does.

The token arrives as `Authorization: Bearer …`, a `token` query parameter or an
`ocs_token` cookie, and is compared in constant time.
"""

from __future__ import annotations

import hmac
import logging
import re
import secrets
from urllib.parse import quote, unquote

from fastapi import HTTPException, Request, WebSocket, status

COOKIE = "ocs_token"


def generate_token() -> str:
    return secrets.token_urlsafe(24)


def presented_token(conn: Request | WebSocket) -> str | None:
    auth = conn.headers.get("authorization", "")
    if auth.lower().startswith("bearer "):
        return auth[7:].strip()
    cookie = conn.cookies.get(COOKIE)
    return conn.query_params.get("token") or (unquote(cookie) if cookie else None)


def token_ok(conn: Request | WebSocket) -> bool:
    expected = conn.app.state.token
    if expected is None:  # bound to loopback
        return True
    given = presented_token(conn)
    return given is not None and hmac.compare_digest(given.encode(), expected.encode())


async def require_token(request: Request) -> None:  # async: needs no worker thread
    if not token_ok(request):
        raise HTTPException(
            status.HTTP_401_UNAUTHORIZED,
            detail="token: this server is on the network; send the token it printed at start "
            "(Authorization: Bearer, ?token= or the ocs_token cookie)",
            headers={"WWW-Authenticate": "Bearer"},
        )


def token_cookie(token: str) -> bytes:
    """The Set-Cookie value the server sends from a `?token=` link: not readable by
    scripts, never sent cross-site; the token quoted (it may hold `+/%&`)."""
    return f"{COOKIE}={quote(token, safe='')}; Path=/; HttpOnly; SameSite=Strict".encode()


_TOKEN_IN_TEXT = re.compile(r"(token=)[^&\s\"']*")


class RedactTokens(logging.Filter):
    """Access and WebSocket log lines without the token of a `?token=` request."""

    def filter(self, record: logging.LogRecord) -> bool:
        message = record.getMessage()
        if "token=" in message:
            record.msg, record.args = _TOKEN_IN_TEXT.sub(r"\1[redacted]", message), ()
        return True


def install_log_redaction() -> None:
    for name in ("uvicorn.access", "uvicorn.error"):
        logger = logging.getLogger(name)
        if not any(isinstance(f, RedactTokens) for f in logger.filters):
            logger.addFilter(RedactTokens())
