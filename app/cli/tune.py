"""`ocsbench tune`: k and T of the correction loop for a rocket, over a Monte Carlo."""

from __future__ import annotations

import argparse
import os
import tempfile
from datetime import date
from pathlib import Path

from pydantic import ValidationError

from sim import table2
from sim.montecarlo import OBJECTIVE_WORDS, OBJECTIVES
from sim.tuning import DEFAULT_FLIGHTS, SearchSpace, TuningResult, tune

from ..errors import InputError, describe_validation_error
from ..vehicle_file import vehicle_toml
from .montecarlo import add_study_options, chunk_mapper, conditions, describe, progress, study_from
from .options import add_json_option, field, vehicle_from
from .output import check_png_path, plot_tuning_map, print_json

# The search space's fields, as the options that set them are called.
OPTION_OF = {
    "gain_min_rad_per_m": "--gain-range",
    "gain_max_rad_per_m": "--gain-range",
    "time_constant_min_s": "--time-constant-range",
    "time_constant_max_s": "--time-constant-range",
    "gain_points": "--map-points",
    "time_constant_points": "--map-points",
    "candidates": "--candidates",
}


def register(commands: argparse._SubParsersAction) -> None:
    p = commands.add_parser("tune", help="tune the loop's k and T over a Monte Carlo dispersion")
    # (--gain/--time-constant: where the search starts)
    add_study_options(p, flights=DEFAULT_FLIGHTS)
    p.add_argument(
        "--objective",
        choices=OBJECTIVES,
        default="p95_abs",
        help="what is minimised, of the corrected range error over the cases: "
        "p95_abs (95 %% land within it; the default), sigma (its RMS), max_abs "
        "(the worst)",
    )
    space = SearchSpace()
    p.add_argument(
        "--gain-range",
        nargs=2,
        metavar=("LOW", "HIGH"),
        type=field(SearchSpace, "gain_max_rad_per_m", unit="rad/m"),
        help=f"the k searched, rad/m, on a log scale (default "
        f"{space.gain_min_rad_per_m:g} {space.gain_max_rad_per_m:g})",
    )
    p.add_argument(
        "--time-constant-range",
        nargs=2,
        metavar=("LOW", "HIGH"),
        type=field(SearchSpace, "time_constant_min_s", unit="s"),
        help=f"the T searched, s (default {space.time_constant_min_s:g} "
        f"{space.time_constant_max_s:g})",
    )
    p.add_argument(
        "--candidates",
        type=field(SearchSpace, "candidates"),
        default=space.candidates,
        metavar="N",
        help=f"loops flown at most, the baseline and the {space.gain_points} x "
        f"{space.time_constant_points} map included (default "
        f"{space.candidates})",
    )
    p.add_argument(
        "--map-points",
        nargs=2,
        metavar=("K", "T"),
        type=field(SearchSpace, "gain_points"),
        help=f"the map's k and T values (default {space.gain_points} {space.time_constant_points})",
    )
    p.add_argument("--plot", metavar="FILE.png", help="the objective over the k x T map")
    p.add_argument(
        "--write",
        metavar="FILE.toml",
        help="write the vehicle (--vehicle's, else the default) with the tuned "
        "[loop] to FILE.toml (rewritten whole: its comments are the generated "
        "ones)",
    )
    add_json_option(p)
    p.set_defaults(run=run)


def _space(args: argparse.Namespace) -> SearchSpace:
    for option, pair in (
        ("--gain-range", args.gain_range),
        ("--time-constant-range", args.time_constant_range),
    ):
        if pair and pair[0] >= pair[1]:
            raise InputError(f"{option}: LOW must be below HIGH, got {pair[0]:g} {pair[1]:g}")
    given = {"candidates": args.candidates}
    if args.gain_range:
        given |= dict(zip(("gain_min_rad_per_m", "gain_max_rad_per_m"), args.gain_range))
    if args.map_points:
        given |= dict(zip(("gain_points", "time_constant_points"), args.map_points))
    if args.time_constant_range:
        given |= dict(zip(("time_constant_min_s", "time_constant_max_s"), args.time_constant_range))
    try:
        return SearchSpace(**given)
    except ValidationError as exc:
        message = describe_validation_error(exc)
        name, _, rest = message.partition(": ")
        if name in OPTION_OF:
            message = f"{OPTION_OF[name]}: {rest}"
        raise InputError(message) from None


def check_toml_path(path: str) -> None:
    if not path.lower().endswith(".toml"):
        raise InputError(f"--write: the file must end in .toml, got {path}")
    if Path(path).is_dir():
        raise InputError(f"--write: {path} is a directory")
    if Path(path).exists() and not os.access(path, os.W_OK):
        raise InputError(f"--write: cannot write {path}: permission denied")
    parent = Path(path).resolve().parent
    if not parent.is_dir():
        raise InputError(f"--write: no such directory: {parent}")
    if not os.access(parent, os.W_OK):
        raise InputError(f"--write: cannot write in {parent}")


def write_vehicle(path: str, text: str) -> None:
    """Atomically: a crash mid-write leaves the old file, never half a vehicle."""
    target = Path(path).resolve()
    try:
        fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=".ocsbench-", suffix=".toml")
        with os.fdopen(fd, "w", encoding="utf-8") as handle:
            handle.write(text)
        os.replace(tmp, target)
    except OSError as exc:
        raise InputError(f"--write: cannot write {path}: {exc.strerror}") from None


def run(args: argparse.Namespace) -> None:
    config, dispersion = study_from(args)
    space = _space(args)
    for path, check in ((args.plot, check_png_path), (args.write, check_toml_path)):
        if path:
            check(path)
    with chunk_mapper(args) as mapper:
        result = tune(
            config,
            dispersion,
            args.objective,
            space,
            mapper,
            lambda done, total: progress(done, total, "candidates"),
        )
    if len(result.candidates) < space.candidates:  # the search ended before its budget
        progress(len(result.candidates), len(result.candidates), "candidates")
    # The study's Table 2 sweep flown by the starting and by the tuned loop.
    rows = {
        "baseline": table2(config),
        "tuned": table2(config.model_copy(update={"loop": result.loop()})),
    }
    if args.plot:
        plot_tuning_map(
            result,
            args.plot,
            f"wind model {config.wind_model} (rockets), "
            f"{config.effective_reference_wind_model} (RM)",
        )
    if args.write:
        write_vehicle(
            args.write,
            vehicle_toml(vehicle_from(args), result.loop(), _tuned_for(result, config, dispersion)),
        )
    if args.json:
        sweep = [
            {
                "wind_deviation_mps": b.wind_deviation_mps,
                "paper_corrected_m": b.paper_corrected_m,
                "baseline_corrected_m": b.corrected_m,
                "tuned_corrected_m": t.corrected_m,
            }
            for b, t in zip(rows["baseline"], rows["tuned"], strict=True)
        ]
        print_json({**conditions(config, dispersion), **result.document(), "table2": sweep})
        return
    _print(result, config, dispersion, rows, args)


def _tuned_for(result: TuningResult, config, dispersion) -> str:
    """What the written [loop] was tuned for: gains are a launch's, not the rocket's."""
    return (
        f"Tuned by `ocsbench tune` ({date.today().isoformat()}): "
        f"{OBJECTIVE_WORDS[result.objective]} {result.objective_m:.1f} m (the starting "
        f"loop {result.baseline_objective_m:.1f} m, none {result.uncorrected_objective_m:.1f} "
        f"m)\nover {result.flights:,} cases, seed {dispersion.seed}, "
        f"{describe(config, dispersion)};\n"
        f"γ0 {config.pitch_rad:g} rad. For another launch (range, wind), "
        "tune again."
    )


def _print(result: TuningResult, config, dispersion, rows: dict, args) -> None:
    what = OBJECTIVE_WORDS[result.objective]
    print(f"{result.flights:,} cases (seed {dispersion.seed}), {describe(config, dispersion)}")
    print(
        f"objective: {what} of the corrected range error; {len(result.candidates)} loops "
        f"flown (α limit {result.alpha_limit_rad:g} rad, fixed)"
    )
    # (the fin command at its limit: alpha follows it through the lag)
    print(f"{'':<22} {'k, rad/m':>11} {'T, s':>7} {what + ', m':>16} {'fin at limit':>12}")
    for label, c in (("starting loop", result.baseline), ("tuned", result.best)):
        print(
            f"{label:<22} {c.gain_rad_per_m:>11.4g} {c.time_constant_s:>7.3f} "
            f"{c.objective_m:>16.1f} {100 * c.saturated_share:>11.1f}%"
        )
    print(f"{'no correction':<22} {'':>11} {'':>7} {result.uncorrected_objective_m:>16.1f}")
    if result.best is result.baseline:
        print("no loop flown did better than the starting one: it is kept")
    print(f"map ({what}, m): k down, T across")
    header = " ".join(f"{t:>8.3f}" for t in result.map_time_constants_s)
    print(f"{'k | T':>11} {header}")
    for k, row in zip(result.map_gains_rad_per_m, result.map_objective_m, strict=True):
        print(f"{k:>11.3g} " + " ".join(f"{v:>8.1f}" for v in row))
    print("Table 2 sweep, corrected range, m")
    print(f"{'ΔVw m/s':>7} {'paper':>8} {'starting':>9} {'tuned':>9}")
    for b, t in zip(rows["baseline"], rows["tuned"], strict=True):
        print(
            f"{b.wind_deviation_mps:>+7.0f} {b.paper_corrected_m:>8,.0f} "
            f"{b.corrected_m:>9,.0f} {t.corrected_m:>9,.0f}"
        )
    loop = result.loop()
    print(
        f"re-check: ocsbench montecarlo --flights {result.flights} --seed {dispersion.seed} "
        f"--gain {loop.gain_rad_per_m!r} --time-constant {loop.time_constant_s!r} --json "
        f"(and this command's other options): corrected.{result.objective}_m is "
        f"{result.objective_m!r}"
    )
    for path, what_file in ((args.plot, "plot"), (args.write, "vehicle file")):
        if path:
            print(f"{what_file}: {path}")
