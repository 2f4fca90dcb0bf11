"""`ocsbench serve`: the API (and, with the dashboard, the UI) on the network."""

from __future__ import annotations

import argparse
from pathlib import Path
from urllib.parse import quote

from pydantic import ValidationError

from ..connect import addresses, phone_links, qr_text
from ..errors import InputError, describe_validation_error
from ..resources import guide_built
from ..settings import Settings
from .options import field


def register(commands: argparse._SubParsersAction) -> None:
    p = commands.add_parser("serve", help="start the server (API, device link, database)")
    p.add_argument("--host", help="bind address (default OCS_HOST or 127.0.0.1)")
    p.add_argument("--port", type=field(Settings, "port"), help="port (default OCS_PORT or 8000)")
    p.add_argument(
        "--vehicle",
        metavar="FILE.toml",
        help="the rocket the server flies, with its curve files (default OCS_VEHICLE_FILE, "
        "else the study's vehicle)",
    )
    p.set_defaults(run=run_serve)


def run_serve(args: argparse.Namespace) -> None:
    import uvicorn

    from ..connections import server_config
    from ..housekeeping import limit_malloc_arenas
    from ..main import create_app
    from ..studies import start_pool_server

    given = (("host", args.host), ("port", args.port), ("vehicle_file", args.vehicle))
    overrides = {k: v for k, v in given if v is not None}
    try:
        settings = Settings(**overrides)
    except ValidationError as exc:
        raise InputError(describe_validation_error(exc)) from None
    app = create_app(settings)
    shown = "127.0.0.1" if settings.host in ("0.0.0.0", "::") else settings.host
    base = f"http://{shown}:{settings.port}"
    # A generated token is shown once, inside the links to open (one per address); a
    # token the user set in OCS_TOKEN is never echoed (they know it).
    link = f"?token={quote(app.state.token, safe='')}" if app.state.token_generated else ""
    for address in addresses(settings):
        print(f"dashboard       http://{address}:{settings.port}/{link}", flush=True)
    phones = phone_links(settings, app.state.token, app.state.token_generated)
    if phones:  # a phone on the same WiFi: scan, and the page opens with the token
        where = "" if phones[0].token_included else " (add ?token=YOUR_OCS_TOKEN)"
        print(f"on a phone      scan for {phones[0].url}{where}", flush=True)
        print(qr_text(phones[0].url), end="", flush=True)
    print(f"OCS Bench API   {base}/api/v1  (docs: {base}/docs)", flush=True)
    if guide_built():
        print(f"manual          {base}/guide/", flush=True)
    else:
        print("manual          not built here (make guide); its pages are in docs/", flush=True)
    if settings.scene:
        print(f"live scene      {base}/scene/  (viser itself on 127.0.0.1 only)", flush=True)
    else:
        print("live scene      off (OCS_SCENE=false)", flush=True)
    print(f"database        {settings.database_path}", flush=True)
    source: Path | str = settings.vehicle_file or "built in"
    rocket = settings.rocket()
    loop = rocket.loop
    print(
        f"vehicle         {rocket.vehicle.name} ({source}); "
        f"loop k {loop.gain_rad_per_m:g} rad/m, T {loop.time_constant_s:g} s, "
        f"α limit {loop.alpha_limit_rad:g} rad "
        f"({'its [loop]' if rocket.has_loop else 'the defaults'})",
        flush=True,
    )
    if app.state.token is not None and not app.state.token_generated:
        print("token           OCS_TOKEN (as set; not shown)", flush=True)
    limit_malloc_arenas()
    start_pool_server()
    config = server_config(
        app,
        settings,
        settings.host,
        settings.port,
        log_level="info",
        # Bounded: a client that keeps a socket open cannot hold the shutdown.
        timeout_graceful_shutdown=settings.shutdown_grace_s,
    )
    uvicorn.Server(config).run()
