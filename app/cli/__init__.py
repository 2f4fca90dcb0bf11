"""`ocsbench`: the command line. Its JSON output is a contract (see the manual, "Command line")."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from typing import NoReturn

from pydantic import ValidationError

from device.client import DeviceError
from sim import IntegrationError, UnreachableRangeError

from ..errors import InputError, describe_validation_error
from . import bench, device, hil, model_error, montecarlo, serve, simulation, tune

EXIT_BAD_INPUT = 2


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line (argparse prints usage + error)."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="ocsbench", description=__doc__)
    commands = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    simulation.register(commands)
    device.register(commands)
    serve.register(commands)
    hil.register(commands)
    montecarlo.register(commands)
    tune.register(commands)
    model_error.register(commands)
    bench.register(commands)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        args.run(args)
    except UnreachableRangeError as exc:
        return _fail(args, str(exc))
    except InputError as exc:
        return _fail(args, str(exc))
    except ValidationError as exc:
        return _fail(args, describe_validation_error(exc))
    except DeviceError as exc:
        print(f"ocsbench {args.command}: device error: {exc}", file=sys.stderr)
        return 1
    except IntegrationError as exc:
        print(f"ocsbench {args.command}: integration failed: {exc}", file=sys.stderr)
        return 1
    except BrokenPipeError:  # `ocsbench table2 | head`
        return 0
    except ValueError as exc:  # the model's own checks ("target_range_m: … not reachable")
        return _fail(args, str(exc))
    return 0


# The model's field names, as the options that set them are called.
OPTION_OF = {
    "target_range_m": "--target-range",
    "range_m": "--range",
    "pitch_rad": "--pitch",
    "wind_mps": "--wind",
    "reference_wind_mps": "--reference-wind",
    "site_altitude_m": "--site-altitude-m",
    "ground_temperature_c": "--ground-temperature-c",
    "ground_pressure_hpa": "--ground-pressure-hpa",
    "wind_profile": "--reference-wind-profile",
    "reference_wind_profile": "--reference-wind-profile",
}


def _fail(args: argparse.Namespace, message: str) -> int:
    field, sep, rest = message.partition(": ")
    if sep and field in OPTION_OF:
        message = f"{OPTION_OF[field]}: {rest}"
    print(f"ocsbench {args.command}: error: {message.splitlines()[0]}", file=sys.stderr)
    return EXIT_BAD_INPUT
