"""The FastAPI application: `create_app(settings)` builds it, its lifespan owns
the long-lived parts (database, device link and emulator, run workers)."""

from __future__ import annotations

import logging
import re
from contextlib import asynccontextmanager

from fastapi import APIRouter, Depends, FastAPI, Request, Response, status
from fastapi.exceptions import RequestValidationError
from fastapi.openapi.docs import get_swagger_ui_html
from fastapi.responses import FileResponse, HTMLResponse, JSONResponse
from fastapi.staticfiles import StaticFiles

from device.client import (
    CommitRefused,
    DeviceBusy,
    DeviceError,
    DeviceRefused,
    DeviceTimeout,
    PushFailed,
    RefusedValue,
)
from device.emulator import EmulatorError
from sim import CorrectionLoop, IntegrationError, UnreachableRangeError, Vehicle

from . import openapi
from .api import configs, connect, flights, health, montecarlo, runs, tuning, unit, units
from .api import scene as scene_relay
from .db import Conflict, Database, NotFound, StaleEdit
from .errors import InvalidFields, Problem, StoredFields, describe_errors, problems_of
from .guard import Guard
from .housekeeping import Housekeeping
from .launch import derive, of_this_table
from .resources import GUIDE_DIR, STATIC_DIR, guide_built
from .runs import RunManager
from .scene import LiveScene
from .schemas import ERROR_RESPONSES, LAUNCH_FIELDS, LaunchInputs
from .security import generate_token, install_log_redaction, require_token
from .settings import Settings
from .streams import ReplayCache, Slots
from .studies import StudyManager, TooManyStudies
from .unit import UnitTracker
from .unit_link import UnitLink

log = logging.getLogger("ocsbench")
API_PREFIX = "/api/v1"


def create_app(settings: Settings | None = None) -> FastAPI:
    settings = settings or Settings()

    @asynccontextmanager
    async def lifespan(app: FastAPI):
        install_log_redaction(app.state.token)  # (again: uvicorn configures its loggers later)
        db = Database(settings.database_path)
        aborted = db.abort_interrupted_runs()
        if aborted:
            log.warning("marked %d interrupted run(s) aborted", aborted)
        link = UnitLink(settings.device_url, key=settings.device_key())
        try:
            link.start()
        except EmulatorError as exc:  # the API still serves; device routes answer 503
            log.error("device emulator did not start: %s", exc)
        app.state.settings = settings
        app.state.db = db
        app.state.unit_link = link
        scene = None  # OCS_SCENE=false, or it did not start: /scene/ answers 503
        if settings.scene:
            scene = LiveScene(settings.viser_port)
            try:
                scene.start()
            except OSError as exc:  # the API still serves
                log.error("live scene did not start on port %d: %s", settings.viser_port, exc)
                scene = None
        app.state.scene = scene
        app.state.runs = RunManager(db, on_finished=scene.play if scene else None)
        app.state.replays = ReplayCache(db, max_open=settings.max_streams)
        app.state.scene_sockets = Slots("scene sockets", settings.max_streams)
        app.state.studies = StudyManager(db, most_at_once=settings.max_running_studies)
        rocket = settings.rocket()
        # The vehicle flown, and the loop a configuration's empty loop fields fly.
        app.state.vehicle, app.state.loop = rocket.vehicle, rocket.loop
        app.state.unit = UnitTracker(db, link)
        complete_configs(db, app.state.vehicle, app.state.loop)
        try:  # what the unit holds now, before anyone reads a state saved before the stop
            app.state.unit.hello()
        except DeviceError as exc:
            log.warning("the device does not answer at start: %s", exc)
        housekeeping = Housekeeping()
        housekeeping.start()
        try:
            yield
        finally:
            await housekeeping.stop()
            app.state.runs.shutdown()
            app.state.unit.shutdown()
            app.state.studies.shutdown()
            if scene is not None:
                scene.stop()
            link.stop()
            db.close()

    app = FastAPI(
        title="OCS Bench",
        version="0.1.0",
        summary="Launch preparation for an onboard range-correction unit",
        lifespan=lifespan,
        docs_url=None,  # served below from the vendored Swagger UI: the field has no internet
    )

    # (request.app, not a closure over app: FastAPI keeps endpoints in an LRU cache of
    # 4,096, so a closure would keep every app built in one process, tests' included.)
    @app.get("/docs", include_in_schema=False)
    async def docs(request: Request) -> HTMLResponse:
        return get_swagger_ui_html(
            openapi_url=request.app.openapi_url,
            title="OCS Bench API",
            swagger_js_url="/vendor/swagger-ui/swagger-ui-bundle.js",
            swagger_css_url="/vendor/swagger-ui/swagger-ui.css",
            swagger_favicon_url="/vendor/swagger-ui/favicon-32x32.png",
        )

    # A browser asks for /favicon.ico on its own (the docs page, a bare URL): the icon.
    @app.get("/favicon.ico", include_in_schema=False)
    async def favicon() -> FileResponse:
        return FileResponse(STATIC_DIR / "favicon.svg", media_type="image/svg+xml")

    # Set before any request: the token is required off loopback, generated if absent.
    app.state.token = None if settings.loopback else (settings.token or generate_token())
    app.state.token_generated = not settings.loopback and settings.token is None

    api = APIRouter(
        prefix=API_PREFIX, dependencies=[Depends(require_token)], responses=ERROR_RESPONSES
    )
    for module in (health, flights, configs, runs, montecarlo, tuning, unit, units, connect):
        api.include_router(module.router)
    api.include_router(scene_relay.api_router)
    api.add_api_route(
        "/{rest:path}", _allowed_methods, methods=["OPTIONS"], include_in_schema=False
    )
    app.include_router(api)
    app.include_router(runs.ws_router, prefix=API_PREFIX)  # checks the token itself
    app.include_router(scene_relay.router)  # /scene/: the viser page and socket, token-checked
    # The manual, as built (`make guide`; the wheel carries it), under the dashboard's
    # rules: static pages with no data in them.
    if guide_built():
        app.mount("/guide", StaticFiles(directory=GUIDE_DIR, html=True), name="guide")
    else:
        app.add_api_route(
            "/guide/{rest:path}", _guide_not_built, methods=["GET", "HEAD"], include_in_schema=False
        )
    # The dashboard: static files, no data in them (the API behind them checks the token).
    app.mount("/", StaticFiles(directory=STATIC_DIR, html=True), name="dashboard")
    _install_error_handlers(app)
    openapi.install(app)
    app.add_middleware(Guard, settings=settings, token=app.state.token)
    install_log_redaction(app.state.token)
    return app


# Launch inputs added by later versions: a configuration saved before has none, and
# was flown with the default (so a rename later is not taken for an edit).
NEW_INPUTS = (
    "wind_model",
    "reference_wind_model",
    "charge_temperature_c",
    "thrust_curve_file",
    "drag_curve_file",
    "drag_form_factor",
    "site_altitude_m",
    "ground_temperature_c",
    "ground_pressure_hpa",
    "wind_profile_file",
    "reference_wind_profile_file",
    "gain_rad_per_m",
    "time_constant_s",
    "alpha_limit_rad",
)


def complete_configs(db: Database, vehicle: Vehicle, loop: CorrectionLoop) -> None:
    """Configurations saved before gamma0 and the block were stored with them get
    both now; one whose inputs are incomplete stays without (it says so). One whose
    block is an earlier parameter table's (a firmware update added a parameter) is
    derived again, and its pushes are void: the unit can hold only this table's."""
    for row in db.list_configs():
        missing = {
            k: LaunchInputs.model_fields[k].default
            for k in LAUNCH_FIELDS
            if k not in row["inputs"] and k in NEW_INPUTS
        }
        if missing:  # saved before there was a choice: the value it was flown with, stated
            db.set_config_inputs(row["id"], {**row["inputs"], **missing})
        derived = row["derived"]
        # (its block, when an earlier parameter table's)
        earlier = None if derived is None or of_this_table(derived) else derived
        earlier_table = earlier is not None
        if derived is not None and not earlier_table:
            continue
        try:
            inputs = LaunchInputs(
                **{k: row["inputs"][k] for k in LAUNCH_FIELDS if k in row["inputs"]}
            )
            # the vehicle it was saved with, not today's default
            own = Vehicle(**earlier["vehicle"]) if earlier is not None else vehicle
            flown = earlier.get("loop") if earlier is not None else None  # (and its loop)
            own_loop = CorrectionLoop(**flown) if flown else loop
            db.set_config_derived(row["id"], derive(inputs, own, own_loop).derived())
        except ValueError as exc:  # (InvalidFields: a curve file or charge today's rules refuse)
            log.warning("configuration %d stays incomplete: %s", row["id"], exc)
            continue
        if earlier_table:
            db.void_pushes(
                "the unit's parameter table changed since (a firmware update): push it again",
                config_id=row["id"],
            )


def _path_of(template: str) -> re.Pattern:
    """An OpenAPI path template as a pattern: each {name} one segment."""
    parts = re.split(r"\{[^/}]+\}", template)
    return re.compile("[^/]+".join(re.escape(part) for part in parts))


def _guide_not_built(rest: str = "") -> HTMLResponse:
    """/guide/ in a clone whose manual is not built yet: how to build it, not a 404."""
    return HTMLResponse(
        "<!doctype html><title>OCS Bench manual</title><p>The manual is not built here: "
        "run <code>make guide</code> in the clone (an installed package carries it built); "
        "its pages are also in <code>docs/</code>.</p>",
        status_code=404,
    )


async def _allowed_methods(rest: str, request: Request) -> Response:
    """OPTIONS on an API path: the methods it takes (no CORS: cross-site is closed);
    404 for a path no route has. (Before, the dashboard's files answered it: 405.)"""
    path = f"{API_PREFIX}/{rest}"
    paths = request.app.openapi()["paths"]
    methods = {
        method.upper()
        for template, operations in paths.items()
        if _path_of(template).fullmatch(path)
        for method in operations
    }
    if not methods:
        raise NotFound(f"{path[:80]}: no such API path")
    if "GET" in methods:
        methods.add("HEAD")
    return Response(status_code=204, headers={"Allow": ", ".join(sorted([*methods, "OPTIONS"]))})


def _error(code: int, detail: str, problems: list[Problem] | None = None) -> JSONResponse:
    content: dict = {"detail": detail}
    if problems is not None:
        content["errors"] = [{"field": p.field, "message": p.message} for p in problems]
    return JSONResponse(status_code=code, content=content)


def _install_error_handlers(app: FastAPI) -> None:
    @app.exception_handler(RequestValidationError)
    async def invalid(request: Request, exc: RequestValidationError):
        where = ("body", "query", "path")
        detail = describe_errors(exc.errors(), skip_locations=where)
        return _error(422, detail, problems_of(exc.errors(), skip_locations=where))

    @app.exception_handler(InvalidFields)
    async def invalid_fields(request: Request, exc: InvalidFields):
        code = 409 if isinstance(exc, StoredFields) else 422
        return _error(code, str(exc), exc.problems)

    handlers = {
        NotFound: status.HTTP_404_NOT_FOUND,
        Conflict: status.HTTP_409_CONFLICT,
        # (an unreachable range reaches here only if a route did not name its input)
        UnreachableRangeError: status.HTTP_422_UNPROCESSABLE_CONTENT,
        IntegrationError: status.HTTP_422_UNPROCESSABLE_CONTENT,
        RefusedValue: status.HTTP_409_CONFLICT,
        CommitRefused: status.HTTP_409_CONFLICT,
        DeviceRefused: status.HTTP_409_CONFLICT,
        DeviceTimeout: status.HTTP_504_GATEWAY_TIMEOUT,
        PushFailed: status.HTTP_409_CONFLICT,
        DeviceBusy: status.HTTP_503_SERVICE_UNAVAILABLE,
        DeviceError: status.HTTP_503_SERVICE_UNAVAILABLE,
    }

    @app.exception_handler(StaleEdit)
    async def stale(request: Request, exc: StaleEdit):
        current = configs.config_out(exc.current, request.app.state.unit)
        content = {"detail": str(exc), "current": current.model_dump()}
        return JSONResponse(status_code=status.HTTP_409_CONFLICT, content=content)

    @app.exception_handler(TooManyStudies)
    async def busy(request: Request, exc: TooManyStudies):
        response = _error(status.HTTP_429_TOO_MANY_REQUESTS, str(exc))
        response.headers["Retry-After"] = str(exc.retry_after_s)
        return response

    for exc_type, code in handlers.items():

        async def handler(request: Request, exc: Exception, code: int = code):
            return _error(code, str(exc))

        app.add_exception_handler(exc_type, handler)
