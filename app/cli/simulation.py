"""The simulation commands: vehicle, simulate, table2, pitch, calibrate."""

from __future__ import annotations

import argparse
import math

from sim import (
    CALIBRATION_RANGE_M,
    TABLE2_PITCH_RAD,
    TABLE2_REFERENCE_WIND_MPS,
    CorrectionLoop,
    calibrate_drag,
    simulate,
    solve_pitch,
    table2,
)
from sim.config import DEFAULT_PITCH_RAD, DEFAULT_WIND_MPS

from ..errors import InputError
from ..flights import pitch_document, table2_document
from ..vehicle_file import read_vehicle_file, vehicle_toml
from .options import (
    PITCH,
    PITCH_DEG,
    RANGE,
    WIND,
    add_json_option,
    add_loop_options,
    add_vehicle_option,
    add_wind_model_options,
    config_from,
    loop_from,
    one_of,
    vehicle_from,
    wind_models_from,
)
from .output import (
    air_label,
    check_png_path,
    drag_label,
    fmt_m,
    plot_table2,
    print_json,
    wind_label,
    write_series_csv,
)


def register(commands: argparse._SubParsersAction) -> None:
    p = commands.add_parser("vehicle", help="print the vehicle (TOML to edit, or --json)")
    add_vehicle_option(p)
    add_json_option(p)
    p.set_defaults(run=run_vehicle)

    p = commands.add_parser("simulate", help="fly one flight to impact")
    pitch = p.add_mutually_exclusive_group()
    pitch.add_argument("--pitch", type=PITCH, metavar="RAD", help="gamma0, rad (default 0.785)")
    pitch.add_argument("--pitch-deg", type=PITCH_DEG, metavar="DEG", help="gamma0, degrees")
    p.add_argument(
        "--wind",
        type=WIND,
        metavar="MPS",
        help="actual, >0 headwind (default 10; not with --wind-profile)",
    )
    p.add_argument(
        "--reference-wind",
        type=WIND,
        metavar="MPS",
        help="RM wind (default: --wind; not with --reference-wind-profile)",
    )
    p.add_argument("--correction", action="store_true", help="engage the correction loop")
    p.add_argument("--csv", metavar="FILE", help="write the time series (every 10 ms)")
    add_wind_model_options(p)
    add_loop_options(p)
    add_vehicle_option(p)
    add_json_option(p)
    p.set_defaults(run=run_simulate)

    p = commands.add_parser("table2", help="the study's Table 2 sweep beside this model")
    p.add_argument("--plot", metavar="FILE.png", help="range vs wind deviation, both curves")
    add_wind_model_options(p, actual_profile=False)  # (the sweep is around the reference)
    add_loop_options(p)
    add_vehicle_option(p)
    add_json_option(p)
    p.set_defaults(run=run_table2)

    p = commands.add_parser("pitch", help="gamma0 (low branch) for a target range")
    p.add_argument("--range", type=RANGE, required=True, metavar="M", dest="range_m")
    p.add_argument(
        "--wind",
        type=WIND,
        metavar="MPS",
        help="the reference model's wind (or --reference-wind-profile)",
    )
    add_wind_model_options(p, actual_profile=False)
    add_vehicle_option(p)
    add_json_option(p)
    p.set_defaults(run=run_pitch)

    p = commands.add_parser("calibrate", help="the drag coefficient for the calibration flight")
    p.add_argument("--target-range", type=RANGE, default=CALIBRATION_RANGE_M, metavar="M")
    p.add_argument("--pitch", type=PITCH, default=TABLE2_PITCH_RAD, metavar="RAD")
    p.add_argument("--wind", type=WIND, default=TABLE2_REFERENCE_WIND_MPS, metavar="MPS")
    # (a calibration flight has no RM, and one constant wind: the published flight's)
    add_wind_model_options(p, reference=False, actual_profile=False)
    add_vehicle_option(p)
    add_json_option(p)
    p.set_defaults(run=run_calibrate)


def run_vehicle(args: argparse.Namespace) -> None:
    vehicle = vehicle_from(args)
    if args.json:
        print_json(vehicle.model_dump(mode="json"))
    else:  # the TOML, with the file's [loop] when it has one (a file without one flies
        # the defaults, and its TOML says no more than that)
        own = args.vehicle and read_vehicle_file(args.vehicle).has_loop
        print(vehicle_toml(vehicle, loop_from(args) if own else None), end="")


def _pitch_rad(args: argparse.Namespace) -> float:
    """--pitch-deg or --pitch (their types check the bounds), 0.785 rad by default."""
    if args.pitch_deg is not None:
        return math.radians(args.pitch_deg)
    return DEFAULT_PITCH_RAD if args.pitch is None else args.pitch


def run_simulate(args: argparse.Namespace) -> None:
    models = wind_models_from(args)
    one_of(args.wind, "--wind", models["wind_profile"], "--wind-profile")
    one_of(
        args.reference_wind,
        "--reference-wind",
        models["reference_wind_profile"],
        "--reference-wind-profile",
    )
    config = config_from(
        args,
        models,
        pitch_rad=_pitch_rad(args),
        wind_mps=DEFAULT_WIND_MPS if args.wind is None else args.wind,
        reference_wind_mps=args.reference_wind,
        correction=args.correction,
    )
    result = simulate(config, series=bool(args.csv))
    if args.csv:
        assert result.series is not None  # (asked for with --csv)
        write_series_csv(result.series, args.csv)
    if args.json:
        print_json(result.summary())
        return
    s = result.summary()
    print(f"pitch            {s['pitch_rad']:.4f} rad ({s['pitch_deg']:.2f} deg)")
    print(
        f"wind             {wind_label(s['wind_mps'], s['wind_profile'])} actual, "
        f"{wind_label(s['reference_wind_mps'], s['reference_wind_profile'])} reference"
    )
    print(f"air              {air_label(s)}")
    print(f"wind model       {s['wind_model']} (rocket), {s['reference_wind_model']} (reference)")
    loop = config.loop
    print(
        f"correction       {'on' if config.correction else 'off'} (k {loop.gain_rad_per_m:g} "
        f"rad/m, T {loop.time_constant_s:g} s, α limit {loop.alpha_limit_rad:g} rad)"
    )
    print(f"range            {fmt_m(result.range_m)}")
    if result.reference_range_m is not None:
        print(f"reference range  {fmt_m(result.reference_range_m)}")
    print(f"flight time      {result.flight_time_s:.2f} s")
    print(f"apogee           {fmt_m(result.apogee_m)}")
    print(f"max speed        {result.max_speed_mps:.1f} m/s")
    if args.csv:
        print(f"time series      {args.csv} ({len(result.series or ())} samples)")


def run_table2(args: argparse.Namespace) -> None:
    if args.plot:
        check_png_path(args.plot)
    base = config_from(args)
    vehicle = base.vehicle
    try:
        rows = table2(base)
    except ValueError as exc:  # a deviation beyond the wind bounds at some level
        raise InputError(str(exc).splitlines()[0]) from None
    if args.plot:
        plot_table2(rows, args.plot, drag_label(vehicle, 4))
    if args.json:
        print_json(table2_document(vehicle, rows, base))
        return
    profile = base.reference_wind_profile
    reference = (
        f"the reference wind profile ({len(profile.altitudes_m)} rows, ΔVw added at every level)"
        if profile is not None
        else f"reference wind {TABLE2_REFERENCE_WIND_MPS:g} m/s headwind"
    )
    print(
        f"Table 2 — {reference}, γ0 = {TABLE2_PITCH_RAD} rad, {drag_label(vehicle)}; wind "
        f"model {base.wind_model} (rocket), {base.effective_reference_wind_model} (reference); "
        f"{air_label(base.site.summary())}"
    )
    if base.loop != CorrectionLoop():
        print(
            f"(the loop flown is not the default: k {base.loop.gain_rad_per_m:g} rad/m, T "
            f"{base.loop.time_constant_s:g} s, α limit {base.loop.alpha_limit_rad:g} rad)"
        )
    if profile is not None or base.site != type(base.site)():
        print(
            "(the paper's figures are for 10 m/s and the standard atmosphere at sea level: "
            "the differences below are not the model's error)"
        )
    print(f"{'':>7} | {'without correction, m':^30} | {'with correction, m':^30}")
    print(
        f"{'ΔVw m/s':>7} | {'paper':>8} {'model':>9} {'diff':>10} | "
        f"{'paper':>8} {'model':>9} {'diff':>10}"
    )
    for r in rows:
        pct = 100 * r.uncorrected_diff_m / r.paper_uncorrected_m
        print(
            f"{r.wind_deviation_mps:>+7.0f} | {r.paper_uncorrected_m:>8,.0f} "
            f"{r.uncorrected_m:>9,.0f} {r.uncorrected_diff_m:>+5.0f} {pct:>+4.1f}% | "
            f"{r.paper_corrected_m:>8,.0f} {r.corrected_m:>9,.0f} {r.corrected_diff_m:>+10.0f}"
        )
    for label, key in (("without", "uncorrected_m"), ("with", "corrected_m")):
        model = [getattr(r, key) for r in rows]
        paper = [getattr(r, "paper_" + key) for r in rows]
        print(
            f"spread {label} correction: paper {max(paper) - min(paper):,.0f} m, "
            f"model {max(model) - min(model):,.0f} m"
        )
    if args.plot:
        print(f"plot: {args.plot}")


def run_pitch(args: argparse.Namespace) -> None:
    # gamma0 is set from the reference model's flight: its wind and wind model decide.
    models = wind_models_from(args)
    profile = models["reference_wind_profile"]
    one_of(args.wind, "--wind", profile, "--reference-wind-profile")
    if args.wind is None and profile is None:
        raise InputError("--wind: the reference wind is needed (or --reference-wind-profile)")
    model = args.reference_wind_model or args.wind_model
    solution = solve_pitch(
        args.range_m,
        None if args.wind is None else args.wind,
        vehicle_from(args),
        wind_model=model,
        charge_temperature_c=args.charge_temperature_c,
        site=models["site"],
        wind_profile=profile,
    )
    if args.json:
        print_json(
            pitch_document(solution, args.wind_model, args.charge_temperature_c, models["site"])
        )
        return
    print(f"pitch      {solution.pitch_rad:.6f} rad ({solution.pitch_deg:.3f} deg), low branch")
    print(f"range      {fmt_m(solution.range_m)} (target {fmt_m(solution.target_range_m)})")
    print(
        f"max range  {fmt_m(solution.max_range_m)} at {solution.max_range_pitch_rad:.4f} rad "
        f"in {wind_label(solution.wind_mps, profile and 1)} ({solution.wind_model} wind model)"
    )


def run_calibrate(args: argparse.Namespace) -> None:
    vehicle = vehicle_from(args)
    cal = calibrate_drag(
        vehicle,
        target_range_m=args.target_range,
        pitch_rad=args.pitch,
        wind_mps=args.wind,
        wind_model=args.wind_model,
        charge_temperature_c=args.charge_temperature_c,
        site=(site := wind_models_from(args)["site"]),
    )
    name = cal.parameter
    in_use = getattr(vehicle, name)
    if args.json:
        print_json(
            {
                name: cal.value,
                "range_m": cal.range_m,
                "target_range_m": cal.target_range_m,
                "pitch_rad": cal.pitch_rad,
                "wind_mps": cal.wind_mps,
                "wind_model": cal.wind_model,
                **site.summary(),
                "flights": cal.flights,
                f"vehicle_{name}": in_use,
            }
        )
        return
    print(f"{name} = {cal.value:.7f}")
    print(
        f"calibration flight ({cal.wind_model} wind model): γ0 = {cal.pitch_rad} rad, "
        f"{cal.wind_mps:g} m/s headwind -> "
        f"{fmt_m(cal.range_m)} (target {fmt_m(cal.target_range_m)}, {cal.flights} flights)"
    )
    print(f"vehicle in use has {name} = {in_use:.7f}")
    if abs(cal.value - in_use) > 5e-8:
        print(
            "(nothing flies with the new value until it is in a vehicle file: "
            "`ocsbench vehicle > rocket.toml`, edit it, then --vehicle rocket.toml)"
        )
