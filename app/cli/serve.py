"""`ocsbench serve`: the API (and, with the dashboard, the UI) on the network."""

from __future__ import annotations

import argparse

from pydantic import ValidationError

from ..errors import InputError, describe_validation_error
from ..settings import Settings
from .options import within


def register(commands: argparse._SubParsersAction) -> None:
    p = commands.add_parser("serve", help="start the server (API, device link, database)")
    p.add_argument("--host", help="bind address (default OCS_HOST or 127.0.0.1)")
    p.add_argument(
        "--port", type=within(1, 65535, integer=True), help="port (default OCS_PORT or 8000)"
    )
    p.set_defaults(run=run_serve)


def run_serve(args: argparse.Namespace) -> None:
    import uvicorn

    from ..main import create_app

    overrides = {k: v for k, v in (("host", args.host), ("port", args.port)) if v is not None}
    try:
        settings = Settings(**overrides)
    except ValidationError as exc:
        raise InputError(describe_validation_error(exc)) from None
    app = create_app(settings)
    shown = "127.0.0.1" if settings.host in ("0.0.0.0", "::") else settings.host
    base = f"http://{shown}:{settings.port}"
    print(f"dashboard       {base}/", flush=True)
    print(f"OCS Bench API   {base}/api/v1  (docs: {base}/docs)", flush=True)
    print(f"live scene      {base}/scene/  (viser itself on 127.0.0.1 only)", flush=True)
    print(f"database        {settings.database_path}", flush=True)
    if app.state.token is not None:
        origin = "generated" if app.state.token_generated else "from OCS_TOKEN"
        print(f"token ({origin}) {app.state.token}", flush=True)
    uvicorn.run(app, host=settings.host, port=settings.port, log_level="info")
