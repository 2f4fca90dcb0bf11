"""`ocsbench model-error`: what a wrong wind model costs the correction (sim.model_error)."""

from __future__ import annotations

import argparse

from sim.model_error import markdown_table, model_error

from .options import add_json_option, add_loop_options, add_vehicle_option, loop_from, vehicle_from
from .output import check_png_path, plot_model_error, print_json


def register(commands: argparse._SubParsersAction) -> None:
    p = commands.add_parser(
        "model-error",
        help="the Table 2 sweep with the rocket and the RM under either wind model",
    )
    p.add_argument("--plot", metavar="FILE.png", help="range vs wind deviation, every case")
    add_loop_options(p)
    add_vehicle_option(p)
    add_json_option(p)
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> None:
    if args.plot:
        check_png_path(args.plot)
    loop = loop_from(args)
    results = model_error(vehicle_from(args), loop=loop)
    if args.plot:
        plot_model_error(results, args.plot)
    if args.json:
        print_json({"loop": loop.model_dump(), "cases": [r.summary() for r in results]})
        return
    print(
        "Table 2 sweep (reference wind 10 m/s, γ0 = 0.785 rad); errors from the RM's range; "
        f"loop k {loop.gain_rad_per_m:g} rad/m, T {loop.time_constant_s:g} s, α limit "
        f"{loop.alpha_limit_rad:g} rad"
    )
    print(markdown_table(results))
    if args.plot:
        print(f"plot: {args.plot}")
