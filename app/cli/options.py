"""Argument types and shared options of the `ocsbench` commands."""

from __future__ import annotations

import argparse
import math

from sim import Vehicle

from ..vehicle_file import load_vehicle


def number(text: str) -> float:
    """A finite float; argparse names the option in its one-line error."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return value


def count(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
    return value


def add_vehicle_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--vehicle", metavar="FILE.toml", help="vehicle file (see `ocsbench vehicle`)"
    )


def add_json_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def vehicle_from(args: argparse.Namespace) -> Vehicle:
    return load_vehicle(args.vehicle) if args.vehicle else Vehicle()
