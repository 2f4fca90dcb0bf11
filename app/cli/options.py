"""Argument types and shared options of the `ocsbench` commands."""

from __future__ import annotations

import argparse
import math
import os
from pathlib import Path
from typing import TypedDict

from pydantic import ValidationError

from device.pairing import KEY_FILE_ENV, KeyFileError, read_key_file
from sim import WIND_MODELS, CorrectionLoop, FlightConfig, Site, Vehicle, WindModel, WindProfile
from sim.bounds import Bound

from ..curve_files import CurveFileError, parse_wind_csv
from ..errors import InputError, describe_validation_error
from ..schemas import PitchRequest
from ..vehicle_file import read_text, read_vehicle_file


def number(text: str) -> float:
    """A finite float; argparse names the option in its one-line error."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return value


def bounded(bound: Bound, source: object = None):
    """An argparse type: a finite number (a whole one for a whole bound) the bound
    accepts, refused in the bound's own words; argparse names the option. `source`:
    what it sets (a (model, field, scale) or a unit parameter), for the tests that
    check the option refuses exactly what that refuses."""

    def parse(text: str) -> float:
        if bound.integer:
            try:
                value: float = int(text)
            except ValueError:
                raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
        else:
            value = number(text)
        if not bound.accepts(value):
            raise argparse.ArgumentTypeError(bound.refusal(text))
        return value

    parse.__name__ = "whole number" if bound.integer else "number"  # argparse's word for it
    parse.bound = bound  # type: ignore[attr-defined]
    parse.source = source  # type: ignore[attr-defined]
    return parse


def within(low: float, high: float, *, integer: bool = False, unit: str = ""):
    """An argparse type for what only the command line has (a port, a repeat count)."""
    return bounded(Bound(low, high, unit, integer=integer))


def field(model, name: str, *, unit: str = "", scale: float = 1.0):
    """An argparse type with the bounds of a pydantic field (the one definition: whole
    numbers where the field's are)."""
    bound = Bound.of_field(model, name)  # (in its own unit, unless `unit` says another)
    if unit or scale != 1.0:
        bound = bound.scaled(scale, unit or bound.unit)
    return bounded(bound, source=(model, name, scale))


def add_vehicle_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--vehicle", metavar="FILE.toml", help="vehicle file (see `ocsbench vehicle`)"
    )


def add_json_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def vehicle_from(args: argparse.Namespace) -> Vehicle:
    return read_vehicle_file(args.vehicle).vehicle if args.vehicle else Vehicle()


# The shared options' types, with the bounds of the model's own fields.
PITCH = field(FlightConfig, "pitch_rad", unit="rad")
PITCH_DEG = field(FlightConfig, "pitch_rad", unit="deg", scale=180 / math.pi)
WIND = field(FlightConfig, "wind_mps", unit="m/s")
CHARGE_TEMPERATURE = field(FlightConfig, "charge_temperature_c", unit="°C")
RANGE = field(PitchRequest, "range_m", unit="m")
SITE_ALTITUDE = field(Site, "site_altitude_m", unit="m")
GROUND_TEMPERATURE = field(Site, "ground_temperature_c", unit="°C")
GROUND_PRESSURE = field(Site, "ground_pressure_hpa", unit="hPa")


def add_wind_model_options(
    p: argparse.ArgumentParser, reference: bool = True, actual_profile: bool = True
) -> None:
    """The flight's conditions beside its wind: --wind-model (the rocket's), with
    `reference` --reference-wind-model (the RM's, default: --wind-model), and
    --charge-temperature-c; the site's air and the wind profiles (`actual_profile`
    False: a sweep or a dispersion around the reference takes only the RM's).
    argparse refuses other words in one line."""
    p.add_argument(
        "--charge-temperature-c",
        type=CHARGE_TEMPERATURE,
        metavar="T",
        help="the propellant's temperature at launch, °C (the rocket's and the reference "
        "model's; default: the vehicle's charge_reference_temperature_c)",
    )
    p.add_argument(
        "--wind-model",
        choices=WIND_MODELS,
        default="study",
        help="the rocket's: 'study' (the study's equations, the default) or 'relative' "
        "(the body follows the air-relative wind; the manual, 'Wind models')",
    )
    if reference:
        p.add_argument(
            "--reference-wind-model",
            choices=WIND_MODELS,
            help="the reference model's wind model (default: --wind-model)",
        )
    # The weather: the site's air, and the winds by height.
    p.add_argument(
        "--site-altitude-m",
        type=SITE_ALTITUDE,
        default=0.0,
        metavar="M",
        help="the launcher's altitude above sea level (default 0)",
    )
    p.add_argument(
        "--ground-temperature-c",
        type=GROUND_TEMPERATURE,
        metavar="T",
        help="the air's temperature at the launcher, °C (default: the standard "
        "atmosphere's at the site)",
    )
    p.add_argument(
        "--ground-pressure-hpa",
        type=GROUND_PRESSURE,
        metavar="P",
        help="the station pressure at the launcher, hPa (default: the standard "
        "atmosphere's at the site)",
    )
    if actual_profile:
        p.add_argument(
            "--wind-profile",
            metavar="FILE.csv",
            help="the rocket's wind by height: altitude_m,wind_mps rows above the "
            "launcher (> 0 headwind), in place of --wind",
        )
    if reference:
        p.add_argument(
            "--reference-wind-profile",
            metavar="FILE.csv",
            help="the reference model's (the forecast the unit is configured "
            "with); default: the constant reference wind, else the "
            "rocket's",
        )


def one_of(constant, constant_option: str, profile, profile_option: str) -> None:
    """A wind is a constant or a profile, not both: one line naming both options."""
    if constant is not None and profile is not None:
        raise InputError(f"{constant_option}: give {constant_option} or {profile_option}, not both")


def wind_profile_from(path: str | None, option: str) -> WindProfile | None:
    """A profile file's WindProfile (None: none given); a bad file is one InputError
    naming the option, the file and the line."""
    if path is None:
        return None
    try:
        return parse_wind_csv(read_text(Path(path), option), path)
    except CurveFileError as exc:
        raise InputError(f"{option}: {exc}") from None


class SharedOptions(TypedDict):
    """The FlightConfig fields the shared options set (add_wind_model_options)."""

    wind_model: WindModel
    reference_wind_model: WindModel | None
    charge_temperature_c: float | None
    site: Site
    wind_profile: WindProfile | None
    reference_wind_profile: WindProfile | None


def wind_models_from(args: argparse.Namespace) -> SharedOptions:
    """The FlightConfig fields of the shared options: the wind models, the charge
    temperature, the site's air and the wind profiles."""
    try:
        site = Site(
            site_altitude_m=args.site_altitude_m,
            ground_temperature_c=args.ground_temperature_c,
            ground_pressure_hpa=args.ground_pressure_hpa,
        )
    except ValidationError as exc:
        raise InputError(describe_validation_error(exc)) from None
    return {
        "wind_model": args.wind_model,
        "reference_wind_model": getattr(args, "reference_wind_model", None),
        "charge_temperature_c": args.charge_temperature_c,
        "site": site,
        "wind_profile": wind_profile_from(getattr(args, "wind_profile", None), "--wind-profile"),
        "reference_wind_profile": wind_profile_from(
            getattr(args, "reference_wind_profile", None), "--reference-wind-profile"
        ),
    }


def config_from(
    args: argparse.Namespace, models: SharedOptions | None = None, **flight: object
) -> FlightConfig:
    """The flight the options describe: the vehicle (--vehicle), its loop (the loop's
    options over the file's [loop]), the shared options (`models`: wind_models_from's,
    if already read), and the command's own fields in `flight` (the angle, the winds,
    the correction). Every command builds its FlightConfig here."""
    models = wind_models_from(args) if models is None else models
    return FlightConfig(vehicle=vehicle_from(args), loop=loop_from(args), **models, **flight)


def add_loop_options(p: argparse.ArgumentParser) -> None:
    """The correction loop's parameters, with the bounds of sim's fields;
    each left out is the default (sim.CorrectionLoop)."""
    defaults = CorrectionLoop()
    for option, name, unit, what in (
        ("--gain", "gain_rad_per_m", "rad/m", "k, alpha per metre of range difference"),
        ("--time-constant", "time_constant_s", "s", "T of the fin lag"),
        ("--alpha-limit", "alpha_limit_rad", "rad", "the fin travel, the largest |alpha|"),
    ):
        p.add_argument(
            option,
            dest=name,
            type=field(CorrectionLoop, name, unit=unit),
            metavar=unit.split("/")[0].upper(),
            help=f"{what} ({unit}; default {getattr(defaults, name):g})",
        )


def loop_from(args: argparse.Namespace) -> CorrectionLoop:
    """The loop flown: the options given, over the vehicle file's `[loop]`, over the
    defaults."""
    base = read_vehicle_file(args.vehicle).loop if getattr(args, "vehicle", None) else None
    given = {
        name: getattr(args, name)
        for name in CorrectionLoop.model_fields
        if getattr(args, name, None) is not None
    }
    return (base or CorrectionLoop()).model_copy(update=given)


def add_key_option(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--key-file",
        metavar="FILE",
        help=f"the unit's pairing key (64 hex digits, mode 600): a paired unit on WiFi takes "
        f"commits and streams only signed with it (default: ${KEY_FILE_ENV})",
    )


def key_from(args: argparse.Namespace) -> bytes | None:
    """--key-file, else $OCS_DEVICE_KEY_FILE, else no key; a bad file is an InputError."""
    path = args.key_file or os.environ.get(KEY_FILE_ENV) or None
    if path is None:
        return None
    try:
        return read_key_file(path)
    except KeyFileError as exc:
        option = "--key-file" if args.key_file else KEY_FILE_ENV
        raise InputError(f"{option}: {exc}") from None
