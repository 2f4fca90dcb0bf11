"""Connecting a phone or tablet: the links this server is reached at on the local
network, with the token when the server generated it, as text and as QR codes.

A token the user set in OCS_TOKEN is never echoed (they know it): its links leave
it out and say where it goes.
"""

from __future__ import annotations

import io
import ipaddress
import socket
from dataclasses import dataclass
from urllib.parse import quote

import psutil
import segno

from .settings import Settings


def _default_route_address() -> str | None:
    """The address this machine's default route leaves from (no packet is sent: a UDP
    socket's connect only picks the route): the one a phone on the WiFi most likely
    reaches, listed first."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        try:
            probe.connect(("192.0.2.1", 9))  # TEST-NET-1: never routed anywhere real
            return probe.getsockname()[0]
        except OSError:
            return None


def addresses(settings: Settings) -> list[str]:
    """The addresses the server is reached at: the bound one, or on a wildcard bind
    loopback, then the default route's, then every other IPv4 address of an interface
    that is up (link-local ones left out: no phone reaches them)."""
    if settings.host not in ("0.0.0.0", "::"):
        return [settings.host]
    up = {name for name, stats in psutil.net_if_stats().items() if stats.isup}
    found = ["127.0.0.1"]
    preferred = _default_route_address()
    if preferred and not preferred.startswith(("127.", "169.254.")):
        found.append(preferred)
    for name, entries in psutil.net_if_addrs().items():
        found += [
            a.address
            for a in entries
            if name in up
            and a.family == socket.AF_INET
            and a.address not in found
            and not a.address.startswith("169.254.")
        ]
    return found


def _is_loopback(address: str) -> bool:
    if address == "localhost":
        return True
    try:
        return ipaddress.ip_address(address).is_loopback
    except ValueError:
        return False


@dataclass(frozen=True)
class PhoneLink:
    address: str
    url: str
    token_included: bool


def phone_links(settings: Settings, token: str | None, generated: bool) -> list[PhoneLink]:
    """The dashboard's link at each address another device can reach (none when the
    server is bound to loopback)."""
    query = f"?token={quote(token, safe='')}" if token is not None and generated else ""
    return [
        PhoneLink(address, f"http://{address}:{settings.port}/{query}", bool(query))
        for address in addresses(settings)
        if not _is_loopback(address)
    ]


def qr_svg(url: str) -> bytes:
    """A QR code of `url` as SVG, dark on light with a quiet zone (any theme shows it)."""
    out = segno.make(url, error="m")
    buffer = io.BytesIO()
    out.save(
        buffer,
        kind="svg",
        scale=6,
        border=4,
        dark="#000",
        light="#fff",
        title="link to the dashboard",
    )
    return buffer.getvalue()


def qr_text(url: str) -> str:
    """The QR code for a terminal: two rows a character (half blocks)."""
    buffer = io.StringIO()
    segno.make(url, error="m").terminal(out=buffer, compact=True, border=2)
    return buffer.getvalue()
