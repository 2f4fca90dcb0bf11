"""Settings of the server, in one place: environment variables OCS_*, or `.env`."""

from __future__ import annotations

import ipaddress
import math
from pathlib import Path

from pydantic import Field, field_validator
from pydantic_settings import BaseSettings, SettingsConfigDict

from device.pairing import KeyFileError, read_key_file
from sim import CorrectionLoop, Vehicle
from sim.bounds import Bound

from .errors import InputError
from .resources import user_data_dir
from .vehicle_file import VehicleFile, read_vehicle_file


def default_database_url() -> str:
    """The database in the user's data folder (a clone's `make run` gives data/ instead)."""
    return f"sqlite:///{user_data_dir() / 'ocs-bench.sqlite3'}"


PORT = Bound(1, 65535, integer=True)  # a TCP port to listen on


class Settings(BaseSettings):
    model_config = SettingsConfigDict(env_prefix="OCS_", env_file=".env", extra="ignore")

    host: str = "127.0.0.1"
    port: int = PORT.field(8000)
    token: str | None = Field(None, min_length=16, description="required off loopback")
    database_url: str = Field(default_factory=default_database_url)
    device_url: str | None = Field(None, description="empty: start the host emulator")
    device_key_file: Path | None = Field(
        None, description="the unit's pairing key file (mode 600): signs commits and streams"
    )
    vehicle_file: Path | None = Field(
        None,
        description="the rocket the server flies: a vehicle TOML (its curve files "
        "beside it); empty: the study's vehicle",
    )
    scene: bool = Field(
        True, description="serve the live 3-D scene (viser); false: /scene/ answers 503"
    )
    viser_port: int = PORT.field(8080)
    mdns_s: float = Bound(0, 10, "s").field(
        1.5, description="how long GET /device/units listens for mDNS units (0: not)"
    )
    max_study_flights: int = Bound(1, math.inf, integer=True).field(
        1_000_000, description="largest Monte Carlo study"
    )
    max_tuning_flights: int = Bound(1, math.inf, integer=True).field(
        1_000_000,
        description="largest tuning: its cases x (its candidates + 1) (2,000 x 61: about a "
        "minute on two cores; 1,000,000: about 8 minutes)",
    )
    max_running_studies: int = Bound(1, 64, integer=True).field(
        4,
        description="studies and tunings flown at once (they share the pool's workers); "
        "one more is refused 429 with a Retry-After until one ends",
    )
    allowed_hosts: list[str] = Field(
        default_factory=list, description="Host names beyond loopback and this machine's"
    )
    max_body_bytes: int = Bound(1024, 64 * 1024 * 1024, "bytes", integer=True).field(
        256 * 1024, description="largest request body"
    )
    max_streams: int = Bound(1, 10_000, integer=True).field(
        100,
        description="run replays, and scene relays, open at once (WebSockets, each kind; 16 "
        "from one address); more: 1013",
    )
    max_connections: int = Bound(16, 100_000, integer=True).field(
        256,
        description="open connections and sockets in all; more: the oldest waiting for a "
        "request is closed, else the oldest of the address holding the most (app/connections)",
    )
    request_head_timeout_s: float = Bound(1, 300, "s").field(
        10.0,
        description="how long a connection may take to send a complete request head, and "
        "then its body (a slow peer cannot hold a connection)",
    )
    shutdown_grace_s: float = Bound(0, 60, "s").field(
        5.0, description="on SIGTERM, how long open requests and sockets may finish"
    )

    @field_validator("database_url")
    @classmethod
    def _sqlite_only(cls, url: str) -> str:
        if not url.startswith("sqlite:///"):
            raise ValueError(f"OCS_DATABASE_URL must be sqlite:///PATH, got {url!r}")
        return url

    @field_validator("device_key_file")
    @classmethod
    def _usable_key(cls, path: Path | None) -> Path | None:
        if path is not None:
            try:
                read_key_file(path)
            except KeyFileError as exc:
                raise ValueError(f"OCS_DEVICE_KEY_FILE: {exc}") from None
        return path

    @field_validator("vehicle_file", mode="before")
    @classmethod
    def _empty_is_none(cls, value):
        return None if value == "" else value  # OCS_VEHICLE_FILE= (empty): the study's

    @field_validator("vehicle_file")
    @classmethod
    def _readable_vehicle(cls, path: Path | None) -> Path | None:
        if path is not None:
            try:
                read_vehicle_file(path)
            except InputError as exc:  # (its message names the file and what is wrong)
                raise ValueError(str(exc)) from None
        return path

    def rocket(self) -> VehicleFile:
        """The vehicle the server flies and its loop (the file's `[loop]`, else the
        defaults: what a configuration's empty loop fields fly), read when it starts."""
        if self.vehicle_file:
            return read_vehicle_file(self.vehicle_file)
        return VehicleFile(Vehicle(), CorrectionLoop(), has_loop=False)

    def device_key(self) -> bytes | None:
        """The key, read when the server starts (the file is not kept open)."""
        return read_key_file(self.device_key_file) if self.device_key_file else None

    @property
    def database_path(self) -> Path:
        return Path(self.database_url.removeprefix("sqlite:///"))

    @property
    def loopback(self) -> bool:
        """Bound to loopback only: no token needed (nobody else can connect)."""
        if self.host == "localhost":
            return True
        try:
            return ipaddress.ip_address(self.host).is_loopback
        except ValueError:
            return False
