"""The server's door, in front of every route (an ASGI middleware):

- Host allow-list: loopback names, the bound address, this machine's names and
  addresses (and OCS_ALLOWED_HOSTS); anything else is 400 — a page that rebinds
  its own DNS name to 127.0.0.1 cannot talk to the server under that name.
- Origin check on every state-changing request and every WebSocket handshake: no
  Origin (scripts, curl) passes; a browser's must be the server's own (the same
  port, any of the allowed host names); anything else is 403.
- Bodies: JSON only (415 otherwise; a body-less POST is fine), at most
  `max_body_bytes` (413, counted as it arrives, not trusted from Content-Length).
- Security headers on every answer.
"""

from __future__ import annotations

import asyncio
import hmac
import ipaddress
import json
import socket
import time
from urllib.parse import parse_qs, urlencode, urlsplit

import psutil
from starlette.requests import Request
from starlette.types import Scope

from .security import presented_token, token_cookie
from .settings import Settings

STATE_CHANGING = {"POST", "PUT", "PATCH", "DELETE"}
PRIVATE_PAGES = {"/docs", "/openapi.json", "/redoc"}  # outside /api, behind the token too
SECURITY_HEADERS = [
    (b"x-content-type-options", b"nosniff"),
    (b"referrer-policy", b"no-referrer"),
    (b"content-security-policy", b"frame-ancestors 'self'"),
]


def _machine_addresses() -> set[str]:
    names = {socket.gethostname(), socket.getfqdn(), f"{socket.gethostname()}.local"}
    for addresses in psutil.net_if_addrs().values():
        for a in addresses:
            if a.family in (socket.AF_INET, socket.AF_INET6):
                names.add(a.address.split("%")[0])  # an IPv6 address without its zone
    return names


def allowed_hosts(settings: Settings) -> set[str]:
    hosts = {"127.0.0.1", "localhost", "::1", settings.host, *settings.allowed_hosts}
    if not settings.loopback:  # on the network: the names it is reached by
        hosts |= _machine_addresses()
    hosts.discard("0.0.0.0")
    hosts.discard("::")
    return {h.lower() for h in hosts}


def split_host(value: str) -> tuple[str, int | None]:
    """('host', port) of a Host header or an origin's netloc; IPv6 in brackets."""
    value = value.strip().lower()
    if value.startswith("["):
        host, _, rest = value[1:].partition("]")
        port = rest[1:] if rest.startswith(":") else ""
    else:
        host, _, port = value.rpartition(":") if value.count(":") == 1 else (value, "", "")
        if not host:
            host, port = value, ""
    try:
        return host, int(port) if port else None
    except ValueError:
        return host, -1


class Guard:
    def __init__(self, app, settings: Settings, token: str | None = None) -> None:
        self.app = app
        self.settings = settings
        self.token = token
        self.hosts = allowed_hosts(settings)
        self.max_body = settings.max_body_bytes

    async def __call__(self, scope, receive, send):
        if scope["type"] not in ("http", "websocket"):
            return await self.app(scope, receive, send)
        problem = self._request_problem(scope)
        if problem is not None:
            return await self._refuse(scope, send, 400, problem)
        headers = {k.decode("latin-1").lower(): v.decode("latin-1") for k, v in scope["headers"]}
        host, port = split_host(headers.get("host", ""))
        if host not in self.hosts and not self._is_own_address(host):
            detail = f"host: {host[:80]!r} is not a name of this server (OCS_ALLOWED_HOSTS)"
            return await self._refuse(scope, send, 400, detail)
        method = scope.get("method", "GET")
        if scope["type"] == "http" and method == "HEAD":
            # HEAD is GET without the body, everywhere (the API's routes have no HEAD of
            # their own: the dashboard's files answered it, without the token check).
            scope, send, method = {**scope, "method": "GET"}, self._headers_only(send), "GET"
        origin = headers.get("origin")
        checked = scope["type"] == "websocket" or method in STATE_CHANGING
        if origin is not None and checked and not self._same_origin(origin, port, scope):
            detail = (
                f"origin: {origin[:80]!r} is not this server's own; cross-site requests are refused"
            )
            return await self._refuse(scope, send, 403, detail)
        token = self.token
        if scope["type"] == "http" and method == "GET" and token is not None:
            link = self._token_link(scope, token)
            if link is not None:
                return await self._redirect(send, *link)
            if scope["path"] in PRIVATE_PAGES and not self._has_token(scope, token):
                return await self._refuse(
                    scope,
                    send,
                    401,
                    "token: the API's description needs the token on the network, as the API does",
                )
        if scope["type"] == "http" and method in STATE_CHANGING:
            # (a body refused: the connection is closed after the answer, not left
            # reading and discarding the rest of it)
            problem = self._body_problem(headers)
            if problem is not None:
                return await self._refuse(scope, send, *problem, close=True)
            body, refused = await self._whole_body(receive)
            if refused is not None:
                return await self._refuse(scope, send, *refused, close=True)
            receive = self._replaying(body, receive)
        return await self.app(scope, receive, self._with_headers(send, scope))

    @staticmethod
    def _request_problem(scope) -> str | None:
        """A request no route can take: a control character in its path (a CR LF there
        broke the answer's headers and dropped the connection), or two Host headers
        (checked by one and used by the other)."""
        if any(ord(c) < 0x20 or ord(c) == 0x7F for c in scope.get("path", "")):
            return "path: control characters (CR, LF, NUL…) are not allowed"
        if sum(1 for name, _ in scope["headers"] if name.lower() == b"host") > 1:
            return "host: one Host header, not several"
        return None

    def _is_own_address(self, host: str) -> bool:
        try:
            return ipaddress.ip_address(host).is_loopback
        except ValueError:
            return False

    def _same_origin(self, origin: str, port: int | None, scope) -> bool:
        parts = urlsplit(origin)
        if parts.scheme not in ("http", "https") or not parts.netloc:
            return False  # "null" (a sandboxed frame, a file:// page), or junk
        origin_host, origin_port = split_host(parts.netloc)
        origin_port = origin_port or (443 if parts.scheme == "https" else 80)
        own_port = port or scope.get("server", (None, 80))[1]
        return (origin_host in self.hosts or self._is_own_address(origin_host)) and (
            origin_port == own_port
        )

    def _body_problem(self, headers: dict[str, str]) -> tuple[int, str] | None:
        length = headers.get("content-length")
        chunked = "chunked" in headers.get("transfer-encoding", "").lower()
        has_body = chunked or (length is not None and length.strip() not in ("", "0"))
        if not has_body:
            return None
        kind = headers.get("content-type", "").split(";")[0].strip().lower()
        if kind != "application/json":
            return 415, (
                f"content-type: request bodies are application/json here, "
                f"got {kind[:60] or 'none'!r}"
            )
        if length is not None:
            try:
                size = int(length)
            except ValueError:
                return 400, "content-length: not a number"
            if size > self.max_body:
                return 413, too_large(self.max_body, size)
        return None

    async def _whole_body(self, receive) -> tuple[bytes, None] | tuple[None, tuple[int, str]]:
        """The body read here, before any route sees it: counted as it arrives (a
        chunked one too), and all of it within the head's time bound (a peer that
        trickles a body would hold a working connection for ever). (body, None), or
        (None, (status, detail)) when it is refused."""
        parts, seen = [], 0
        bound_s = self.settings.request_head_timeout_s
        deadline = time.monotonic() + bound_s
        while True:
            try:
                message = await asyncio.wait_for(receive(), max(0.0, deadline - time.monotonic()))
            except TimeoutError:
                return None, (
                    408,
                    f"body: not received whole within {bound_s:g} s (OCS_REQUEST_HEAD_TIMEOUT_S)",
                )
            if message["type"] != "http.request":  # the peer left
                return None, (400, "body: the connection closed before the body ended")
            seen += len(message.get("body", b""))
            if seen > self.max_body:
                return None, (413, too_large(self.max_body))
            parts.append(message.get("body", b""))
            if not message.get("more_body", False):
                return b"".join(parts), None

    @staticmethod
    def _replaying(body: bytes, receive):
        """The app's receive: the body read, then the peer's own (its disconnect)."""
        given = False

        async def replay():
            nonlocal given
            if given:
                return await receive()
            given = True
            return {"type": "http.request", "body": body, "more_body": False}

        return replay

    @staticmethod
    def _headers_only(send):
        async def head(message):
            if message["type"] == "http.response.body":
                message = {**message, "body": b""}
            await send(message)

        return head

    def _with_headers(self, send, scope):
        if scope["type"] != "http":
            return send

        async def send_with_headers(message):
            if message["type"] == "http.response.start":
                names = {k.lower() for k, _ in message.get("headers", [])}
                extra = [(k, v) for k, v in SECURITY_HEADERS if k not in names]
                message = {**message, "headers": [*message.get("headers", []), *extra]}
            await send(message)

        return send_with_headers

    @staticmethod
    def _has_token(scope: Scope, token: str) -> bool:
        given = presented_token(Request(scope))
        return given is not None and hmac.compare_digest(given.encode(), token.encode())

    @staticmethod
    def _token_link(scope: Scope, token: str) -> tuple[str, bytes] | None:
        """A page opened from the printed link (`/?token=…`): the token becomes an
        HttpOnly cookie and the address loses it (no token in the address bar, the
        history or a Referer). The API's own `?token=` stays for scripts."""
        path = scope["path"]
        if path.startswith("/api/"):
            return None
        query = parse_qs(scope.get("query_string", b"").decode("latin-1"))
        given = query.pop("token", [None])[0]
        if given is None or not hmac.compare_digest(given.encode(), token.encode()):
            return None
        rest = urlencode(query, doseq=True)
        # A path on this server only: "//evil.example/" (or a backslash after the slash,
        # which browsers read the same) sent the browser, cookie set, to another site.
        path = "/" + path.lstrip("/\\")
        return path + (f"?{rest}" if rest else ""), token_cookie(token)

    async def _redirect(self, send, location: str, cookie: bytes) -> None:
        await send(
            {
                "type": "http.response.start",
                "status": 303,
                "headers": [
                    (b"location", location.encode()),
                    (b"set-cookie", cookie),
                    (b"content-length", b"0"),
                    (b"cache-control", b"no-store"),
                    *SECURITY_HEADERS,
                ],
            }
        )
        await send({"type": "http.response.body", "body": b""})

    async def _refuse(self, scope, send, code: int, detail: str, close: bool = False) -> None:
        if scope["type"] == "websocket":  # before accept: the handshake answers 403
            await send({"type": "websocket.close", "code": 1008, "reason": detail[:120]})
            return
        body = json.dumps({"detail": detail}).encode()
        ending = [(b"connection", b"close")] if close else []
        await send(
            {
                "type": "http.response.start",
                "status": code,
                "headers": [
                    (b"content-type", b"application/json"),
                    (b"content-length", str(len(body)).encode()),
                    *ending,
                    *SECURITY_HEADERS,
                ],
            }
        )
        await send({"type": "http.response.body", "body": body})


def too_large(limit: int, size: int | None = None) -> str:
    got = "" if size is None else f", got {size:,}"
    return f"body: at most {limit:,} bytes (OCS_MAX_BODY_BYTES){got}"
