"""`ocsbench bench`: speed of the simulation core and the server, medians over repeated runs.

A benchmark, not a test: the numbers go into the manual (Speed) with the machine they
ran on; no test asserts them.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

from sim import FlightConfig, Vehicle, simulate, solve_pitch, table2

from .options import add_json_option, add_vehicle_option, vehicle_from, within
from .output import print_json
from .timing import median_ms


def register(commands: argparse._SubParsersAction) -> None:
    p = commands.add_parser("bench", help="time the core, the server and the device loop")
    p.add_argument(
        "--repeat",
        type=within(1, 10_000, integer=True),
        default=51,
        metavar="N",
        help="runs per case",
    )
    p.add_argument("--no-api", action="store_true", help="skip the server's cases")
    p.add_argument("--no-device", action="store_true", help="skip the hardware-in-the-loop cases")
    p.add_argument("--no-tune", action="store_true", help="skip the default tuning (~45 s)")
    p.add_argument(
        "--realtime-s",
        type=within(0.1, 600, unit="s"),
        default=10.0,
        metavar="S",
        help="seconds of flight per real-time case (a full flight: 62)",
    )
    add_vehicle_option(p)
    add_json_option(p)
    p.set_defaults(run=run_bench)


def measure(repeat: int, vehicle: Vehicle | None = None) -> dict[str, object]:
    # The hardest sweep point: actual wind 22 m/s against a 10 m/s reference.
    vehicle = vehicle or Vehicle()
    closed = FlightConfig(vehicle=vehicle, wind_mps=22.0, reference_wind_mps=10.0, correction=True)
    open_loop = closed.model_copy(update={"correction": False})
    sweep_repeat = max(3, repeat // 5)
    return {
        "closed_loop_flight_ms": median_ms(lambda: simulate(closed), repeat),
        "uncorrected_flight_ms": median_ms(lambda: simulate(open_loop), repeat),
        "table2_sweep_ms": median_ms(lambda: table2(open_loop), sweep_repeat),
        "pitch_solve_ms": median_ms(lambda: solve_pitch(11_000.0, 10.0, vehicle), sweep_repeat),
        "closed_loop_flight_with_series_ms": median_ms(
            lambda: simulate(closed, series=True), sweep_repeat
        ),
        "repeat": repeat,
        "machine": _machine(),
    }


def _machine() -> dict[str, object]:
    """What the figures were measured on."""
    return {
        "python": platform.python_version(),
        "implementation": platform.python_implementation(),
        "processor": platform.processor() or platform.machine(),
        "cpus": os.cpu_count(),
        "system": platform.platform(),
    }


def _montecarlo_10k_s() -> float:
    """10,000 dispersed cases (each flown without and with correction), two processes."""
    from concurrent.futures import ProcessPoolExecutor

    from sim.montecarlo import Dispersion, run_montecarlo

    config = FlightConfig(wind_mps=10.0, reference_wind_mps=10.0, correction=True)
    with ProcessPoolExecutor(2) as pool:
        pool.submit(int).result()  # the workers are up before the clock starts
        start = time.perf_counter()
        run_montecarlo(config, Dispersion(flights=10_000, seed=1), pool.map)
        return time.perf_counter() - start


def _tune_default_s() -> float:
    """A default tuning (2,000 cases, at most 60 candidates, 10 m/s +- 4 m/s), two
    processes (its target: 60 s)."""
    from concurrent.futures import ProcessPoolExecutor

    from sim.tuning import TuningDispersion, tune

    config = FlightConfig(wind_mps=10.0, reference_wind_mps=10.0, correction=True)
    with ProcessPoolExecutor(2) as pool:
        pool.submit(int).result()
        start = time.perf_counter()
        tune(config, TuningDispersion(), "p95_abs", map_chunks=pool.map)
        return time.perf_counter() - start


def run_bench(args: argparse.Namespace) -> None:
    result = measure(args.repeat, vehicle_from(args))
    if not args.no_api:
        from .bench_api import measure_api

        result.update(measure_api(max(5, args.repeat // 2)))
    result["montecarlo_10k_s"] = _montecarlo_10k_s()
    if not args.no_tune:
        result["tune_default_s"] = _tune_default_s()
    if not args.no_device:
        from .bench_device import measure_device

        result.update(measure_device(args.realtime_s))
    if args.json:
        print_json(result)
        return
    for key, value in result.items():
        if key.endswith("_ms"):
            print(f"{key:<36} {value:8.2f} ms")
        elif key.endswith("_per_s"):
            print(f"{key:<36} {value:8.0f} /s per client ({result['stream_clients']} clients)")
        elif key.endswith("_s"):
            print(f"{key:<36} {value:8.2f} s")
    machine = _machine()
    print(f"on {machine['system']}, {machine['cpus']} CPUs, Python {machine['python']}")
