"""Access on the local network: loopback needs no token; any other bind does.

The token arrives as `Authorization: Bearer …`, a `token` query parameter or an
`ocs_token` cookie, and is compared in constant time.
"""

from __future__ import annotations

import hmac
import logging
import re
import secrets
from urllib.parse import quote, quote_plus, unquote, unquote_plus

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


REDACTED = "[redacted]"
_secrets: set[str] = set()  # the tokens of this process's servers
_QUERY = re.compile(r"\?[^\s\"']*")


def _redact_query(query: str) -> str:
    """A query string with the value of every parameter named token, however its name
    is encoded or cased (`tok%65n`, `TOKEN`, repeated), and any value that is a
    server's token, replaced; its parameters otherwise as they came."""
    out = []
    for part in query.split("&"):
        name, eq, value = part.partition("=")
        secret = unquote_plus(name).strip().lower() == "token" or unquote_plus(value) in _secrets
        out.append(f"{name}{eq}{REDACTED}" if secret and eq else part)
    return "&".join(out)


def redact(text: str) -> str:
    """`text` (a log line's path, a whole message) without a token: in a query, by
    name or by value; anywhere else, a server's token in any percent-encoding."""
    text = _QUERY.sub(lambda m: "?" + _redact_query(m.group(0)[1:]), text)
    decoded = unquote_plus(text)
    if any(secret in decoded for secret in _secrets):
        for secret in _secrets:  # (the raw and the usual encodings, then whatever is left)
            for form in (secret, quote(secret, safe=""), quote_plus(secret, safe="")):
                text = text.replace(form, REDACTED)
        if any(secret in unquote_plus(text) for secret in _secrets):
            return "[a line that held the token in an encoding of its own: redacted]"
    return text


class RedactTokens(logging.Filter):
    """Log lines without a token: each text argument redacted in place, so a record
    keeps the arguments its formatter needs (uvicorn's access line takes five)."""

    def filter(self, record: logging.LogRecord) -> bool:
        if isinstance(record.msg, str):
            record.msg = redact(record.msg)
        if isinstance(record.args, tuple):
            record.args = tuple(redact(a) if isinstance(a, str) else a for a in record.args)
        elif isinstance(record.args, dict):
            args = record.args.items()
            record.args = {k: redact(v) if isinstance(v, str) else v for k, v in args}
        return True


def install_log_redaction(token: str | None = None) -> None:
    if token:
        _secrets.add(token)
    for name in ("uvicorn.access", "uvicorn.error"):
        logger = logging.getLogger(name)
        if not any(isinstance(f, RedactTokens) for f in logger.filters):
            logger.addFilter(RedactTokens())
