"""Access on the local network: loopback needs no token; any other bind does.

The token arrives as `Authorization: Bearer …`, a `token` query parameter or an
`ocs_token` cookie, and is compared in constant time.
"""

from __future__ import annotations

import hmac
import secrets

from fastapi import HTTPException, Request, WebSocket, status

COOKIE = "ocs_token"


def generate_token() -> str:
    return secrets.token_urlsafe(24)


def presented_token(conn: Request | WebSocket) -> str | None:
    auth = conn.headers.get("authorization", "")
    if auth.lower().startswith("bearer "):
        return auth[7:].strip()
    return conn.query_params.get("token") or conn.cookies.get(COOKIE)


def token_ok(conn: Request | WebSocket) -> bool:
    expected = conn.app.state.token
    if expected is None:  # bound to loopback
        return True
    given = presented_token(conn)
    return given is not None and hmac.compare_digest(given.encode(), expected.encode())


def require_token(request: Request) -> None:
    if not token_ok(request):
        raise HTTPException(
            status.HTTP_401_UNAUTHORIZED,
            detail="token: this server is on the network; send the token it printed at start "
            "(Authorization: Bearer, ?token= or the ocs_token cookie)",
            headers={"WWW-Authenticate": "Bearer"},
        )
