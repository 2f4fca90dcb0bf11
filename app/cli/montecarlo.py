"""`ocsbench montecarlo`: dispersion of the range, without and with correction."""

from __future__ import annotations

import argparse
import os
import signal
import sys
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor
from contextlib import contextmanager
from dataclasses import asdict

from pydantic import ValidationError

from sim import FlightConfig
from sim.config import DEFAULT_WIND_MPS
from sim.flight import fly_reference
from sim.montecarlo import Dispersion, run_montecarlo

from ..errors import InputError, describe_validation_error
from .extras import need
from .options import (
    PITCH,
    WIND,
    add_json_option,
    add_loop_options,
    add_vehicle_option,
    add_wind_model_options,
    config_from,
    field,
    one_of,
    wind_models_from,
    within,
)
from .output import check_png_path, plot_montecarlo, print_json, wind_label


def register(commands: argparse._SubParsersAction) -> None:
    p = commands.add_parser("montecarlo", help="N dispersed flights: range-error statistics")
    add_study_options(p, flights=1_000)
    p.add_argument("--plot", metavar="FILE.png", help="histograms of the range error")
    add_json_option(p)
    p.set_defaults(run=run)


def add_study_options(p: argparse.ArgumentParser, flights: int) -> None:
    """The options of a dispersion study (montecarlo and tune): the cases, the nominal
    flight, the workers, the wind models, the loop and the vehicle."""
    p.add_argument(
        "--flights",
        type=field(Dispersion, "flights"),
        default=flights,
        metavar="N",
        help=f"cases (default {flights:,})",
    )
    p.add_argument("--seed", type=field(Dispersion, "seed"), default=0)
    p.add_argument("--pitch", type=PITCH, default=0.785, metavar="RAD", help="nominal gamma0")
    p.add_argument(
        "--reference-wind",
        type=WIND,
        metavar="MPS",
        help="the RM's wind (default 10; not with --reference-wind-profile)",
    )
    p.add_argument(
        "--wind-sigma", type=field(Dispersion, "wind_sigma_mps"), default=4.0, metavar="MPS"
    )
    p.add_argument(
        "--thrust-sigma", type=field(Dispersion, "thrust_sigma"), default=0.0, metavar="FRACTION"
    )
    p.add_argument(
        "--launch-speed-sigma",
        type=field(Dispersion, "launch_speed_sigma_mps"),
        default=0.0,
        metavar="MPS",
    )
    p.add_argument(
        "--pitch-sigma", type=field(Dispersion, "pitch_sigma_rad"), default=0.0, metavar="RAD"
    )
    p.add_argument(
        "--profile-sigma",
        type=field(Dispersion, "profile_sigma_mps"),
        default=0.0,
        metavar="MPS",
        help="the wind's part varying along height, 1σ (a "
        "Gauss-Markov process: the manual, 'The site's air and wind "
        "profiles')",
    )
    p.add_argument(
        "--profile-correlation",
        type=field(Dispersion, "profile_correlation_m"),
        default=1_000.0,
        metavar="M",
        help="its correlation height, m (default 1000)",
    )
    p.add_argument(
        "--period",
        type=field(Dispersion, "period_s"),
        default=0.05,
        metavar="S",
        help="loop sample period",
    )
    p.add_argument(
        "--chunk-flights",
        type=field(Dispersion, "chunk_flights"),
        default=Dispersion().chunk_flights,
        metavar="N",
        help="cases a chunk flies together (the random draws are a chunk's: the "
        "same seed gives the same cases only with the same chunks; default "
        f"{Dispersion().chunk_flights:,})",
    )
    p.add_argument(
        "--workers", type=within(1, 256, integer=True), default=os.cpu_count() or 1, metavar="N"
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="a Dask scheduler (tcp://HOST:PORT): chunks go to its workers",
    )
    add_wind_model_options(p, actual_profile=False)  # (winds dispersed around the reference)
    add_loop_options(p)
    add_vehicle_option(p)


def study_from(args: argparse.Namespace) -> tuple[FlightConfig, Dispersion]:
    """The nominal flight (its winds centred on the reference's) and the dispersion."""
    models = wind_models_from(args)
    one_of(
        args.reference_wind,
        "--reference-wind",
        models["reference_wind_profile"],
        "--reference-wind-profile",
    )
    wind = DEFAULT_WIND_MPS if args.reference_wind is None else args.reference_wind
    try:
        config = config_from(
            args,
            models,
            pitch_rad=args.pitch,
            wind_mps=wind,
            reference_wind_mps=wind,
            correction=True,
        )
        dispersion = Dispersion(
            flights=args.flights,
            seed=args.seed,
            wind_sigma_mps=args.wind_sigma,
            thrust_sigma=args.thrust_sigma,
            launch_speed_sigma_mps=args.launch_speed_sigma,
            pitch_sigma_rad=args.pitch_sigma,
            period_s=args.period,
            profile_sigma_mps=args.profile_sigma,
            profile_correlation_m=args.profile_correlation,
            chunk_flights=args.chunk_flights,
        )
    except ValidationError as exc:
        raise InputError(describe_validation_error(exc)) from None
    return config, dispersion


def _ignore_ctrl_c() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)


@contextmanager
def chunk_mapper(args: argparse.Namespace) -> Iterator[Callable | None]:
    """Where the chunks fly: a Dask cluster (--scheduler), a process pool (--workers),
    or here (None: the builtin map). Ctrl-C inside is "cancelled", the pool shut down;
    its workers ignore Ctrl-C (the command's group gets it: an idle worker's traceback
    is not the user's business)."""
    try:
        if args.scheduler:
            distributed = need("distributed")
            try:
                client = distributed.Client(args.scheduler, timeout="10s")
            except OSError as exc:
                raise InputError(f"--scheduler: cannot reach {args.scheduler}: {exc}") from None
            with client:
                yield dask_map(client)
        elif args.workers == 1:
            yield None
        else:
            with ProcessPoolExecutor(args.workers, initializer=_ignore_ctrl_c) as pool:
                yield pool.map
    except KeyboardInterrupt:
        if sys.stderr.isatty():  # (end the progress bar's line: the error is a line of its own)
            print(file=sys.stderr)
        raise InputError("cancelled") from None


def progress(done: int, total: int, what: str = "flights") -> None:
    if sys.stderr.isatty():
        filled = int(30 * done / total)
        print(
            f"\r[{'#' * filled}{'.' * (30 - filled)}] {done:,}/{total:,} {what}",
            end="" if done < total else "\n",
            file=sys.stderr,
            flush=True,
        )


def dask_map(client):
    """An ordered map over a Dask cluster: the same chunks, so the same numbers."""

    def mapper(fn, *columns):
        for future in client.map(fn, *columns, pure=False):
            yield future.result()

    return mapper


def conditions(config: FlightConfig, dispersion: Dispersion) -> dict:
    """What a study flew, for its JSON: the dispersion, winds, air and loop."""
    winds = config.winds()
    return {
        "dispersion": dispersion.model_dump(),
        **config.wind_models(),
        "reference_wind_mps": winds["reference_wind_mps"],
        "reference_wind_profile": winds["reference_wind_profile"],
        **config.site.summary(),
        "loop": config.loop.model_dump(),
    }


def describe(config: FlightConfig, dispersion: Dispersion) -> str:
    """The same in words: the target, the winds and the wind models."""
    winds, d = config.winds(), dispersion
    target = fly_reference(config).range_m
    return (
        f"target (reference) {target:,.1f} m, wind "
        f"{wind_label(winds['reference_wind_mps'], winds['reference_wind_profile'])} "
        f"± {d.wind_sigma_mps:g} m/s (1σ), ± {d.profile_sigma_mps:g} m/s along height; "
        f"wind model {config.wind_model} (rockets), "
        f"{config.effective_reference_wind_model} (reference)"
    )


def run(args: argparse.Namespace) -> None:
    config, dispersion = study_from(args)
    if args.plot:
        check_png_path(args.plot)
    with chunk_mapper(args) as mapper:
        result = run_montecarlo(config, dispersion, mapper, progress)
    if args.plot:
        plot_montecarlo(result, args.plot)
    if args.json:
        print_json({**conditions(config, dispersion), **asdict(result)})
        return
    print(f"{result.flights:,} flights, {describe(config, dispersion)}")
    print(
        f"{'range error, m':<16} {'mean':>8} {'std':>8} {'p5':>8} {'p50':>8} {'p95':>8} "
        f"{'p95 |e|':>8} {'RMS':>8} {'max |e|':>8}"
    )
    for label, s in (("without", result.uncorrected), ("with correction", result.corrected)):
        print(
            f"{label:<16} {s.mean_m:>8.1f} {s.std_m:>8.1f} {s.p5_m:>8.1f} {s.p50_m:>8.1f} "
            f"{s.p95_m:>8.1f} {s.p95_abs_m:>8.1f} {s.sigma_m:>8.1f} "
            f"{s.max_abs_m:>8.1f}"
        )
