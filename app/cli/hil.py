"""`ocsbench hil`: the rocket on this machine, the reference model on the device."""

from __future__ import annotations

import argparse
from typing import Any

from device.analog import AnalogLink, span_for
from device.client import DeviceClient, DeviceError
from device.hil import REALTIME_SPEED, fly_lockstep, fly_realtime, uncorrected
from device.spec import PARAM_INDEX, PARAMETERS
from sim import PAPER_TABLE2, TABLE2_PITCH_RAD, TABLE2_REFERENCE_WIND_MPS, simulate
from sim.bounds import SAMPLE_RATE_HZ

from ..errors import InputError
from .options import (
    PITCH,
    WIND,
    add_json_option,
    add_key_option,
    add_loop_options,
    add_vehicle_option,
    add_wind_model_options,
    bounded,
    config_from,
    key_from,
    wind_models_from,
)
from .output import print_json

SPAN = PARAMETERS[PARAM_INDEX["analog_span_m"]]


def register(commands: argparse._SubParsersAction) -> None:
    p = commands.add_parser("hil", help="fly with the device's reference model in the loop")
    p.add_argument("--port", required=True, metavar="URL", help="tty path, socket://HOST:PORT")
    add_key_option(p)
    p.add_argument("--sweep", action="store_true", help="the Table 2 sweep, as `table2 --json`")
    p.add_argument("--realtime", action="store_true", help="wall-clock paced (default: lockstep)")
    p.add_argument(
        "--rate",
        type=bounded(SAMPLE_RATE_HZ),
        default=100.0,
        metavar="HZ",
        help=f"sample rate, {SAMPLE_RATE_HZ.allowed()}",
    )
    p.add_argument(
        "--speed",
        type=bounded(REALTIME_SPEED),
        default=1.0,
        help=f"x real time, with --realtime, {REALTIME_SPEED.allowed()}",
    )
    p.add_argument("--pitch", type=PITCH, default=TABLE2_PITCH_RAD, metavar="RAD")
    p.add_argument("--wind", type=WIND, default=22.0, metavar="MPS", help="actual wind")
    p.add_argument(
        "--reference-wind",
        type=WIND,
        metavar="MPS",
        help=f"the RM's (default {TABLE2_REFERENCE_WIND_MPS:g}; not with --reference-wind-profile)",
    )
    p.add_argument(
        "--analog",
        action="store_true",
        help="f_m through the study's analog path: the unit's 12-bit DAC, an I/O board's "
        "12-bit ADC (0-3.3 V, noise σ 0.5 code, assumed), one sample late (lockstep only)",
    )
    p.add_argument(
        "--dac-span-m",
        type=bounded(SPAN.bound, source=SPAN),
        metavar="M",
        help="f_m over the DAC's codes, pushed to the unit, with --analog (default: 1.1 x "
        "the reference flight's largest slant range, rounded up to 10 m)",
    )
    # (the rocket flies constant winds in HIL; the unit's RM may fly a forecast profile)
    add_wind_model_options(p, actual_profile=False)
    add_loop_options(p)
    add_vehicle_option(p)
    add_json_option(p)
    p.set_defaults(run=run_hil)


def run_hil(args: argparse.Namespace) -> None:
    models = wind_models_from(args)
    forecast = models["reference_wind_profile"]
    if forecast is not None and (args.sweep or args.reference_wind is not None):
        other = "--sweep" if args.sweep else "--reference-wind"
        raise InputError(
            f"--reference-wind-profile: not with {other} (a HIL rocket flies "
            "constant winds: one flight in --wind against the forecast)"
        )
    reference: float | None
    if args.sweep:
        pitch, reference = TABLE2_PITCH_RAD, TABLE2_REFERENCE_WIND_MPS
        winds = [reference + row[0] for row in PAPER_TABLE2]
    else:
        pitch, winds = args.pitch, [args.wind]
        reference = (
            TABLE2_REFERENCE_WIND_MPS if args.reference_wind is None else args.reference_wind
        )
    config = config_from(
        args,
        models,
        pitch_rad=pitch,
        wind_mps=reference,
        reference_wind_mps=reference,
        correction=True,
    )
    vehicle = config.vehicle
    if forecast is not None:
        reference = None  # (the RM flies the forecast profile: no constant)
    for wind in winds:  # every wind must be a valid flight before the device is touched
        config.model_validate({**config.model_dump(), "wind_mps": wind})
    period = 1.0 / args.rate
    try:
        client = DeviceClient(args.port, timeout_s=1.0, key=key_from(args))
    except DeviceError as exc:
        raise InputError(f"--port: {exc}") from None
    link = None
    if args.analog:
        if args.realtime:
            raise InputError("--analog: with lockstep runs only (not with --realtime)")
        link = AnalogLink(span_m=args.dac_span_m or span_for(config))
    elif args.dac_span_m is not None:
        raise InputError("--dac-span-m: only with --analog")
    with client:
        client.hello()
        if args.realtime:
            result = fly_realtime(client, config, winds, period, args.speed)
        else:
            result = fly_lockstep(client, config, winds, period, link=link)
    open_loop = uncorrected(config, winds, period)
    flown_models = config.wind_models()
    dv_of = (lambda w: None) if reference is None else (lambda w: w - reference)
    document: dict[str, Any]
    if args.sweep:
        document = {
            "reference_wind_mps": reference,
            **config.site.summary(),
            "pitch_rad": pitch,
            **flown_models,
            "drag_coefficient": vehicle.drag_coefficient,
            "rows": [
                {"wind_deviation_mps": dv_of(w), "uncorrected_m": u, "corrected_m": c}
                for w, u, c in zip(winds, open_loop, result.range_m)
            ],
            "timing": result.timing,
        }
    else:
        pure = simulate(config.model_copy(update={"wind_mps": winds[0]})).range_m
        document = {
            "wind_mps": winds[0],
            "reference_wind_mps": reference,
            "reference_wind_profile": config.winds()["reference_wind_profile"],
            **config.site.summary(),
            "pitch_rad": pitch,
            **flown_models,
            "range_m": result.range_m[0],
            "uncorrected_m": open_loop[0],
            "simulation_range_m": pure,
            "landing_time_s": result.landing_time_s[0],
            "timing": result.timing,
        }
    document["loop"] = config.loop.model_dump()
    document["link"] = (
        {
            "kind": "analog",
            "dac_span_m": link.span_m,
            "adc_noise_lsb": link.noise_lsb,
            "delay_samples": link.delay_samples,
            "seed": link.seed,
        }
        if link
        else {"kind": "digital"}
    )
    if args.json:
        print_json(document)
        return
    rows = document.get("rows") or [
        {
            "wind_deviation_mps": dv_of(winds[0]),
            "uncorrected_m": open_loop[0],
            "corrected_m": result.range_m[0],
        }
    ]
    if forecast is not None:
        print(
            f"wind {winds[0]:g} m/s against the forecast profile "
            f"({len(forecast.altitudes_m)} rows) on the unit"
        )
    print(f"{'ΔVw m/s':>8} {'uncorrected':>12} {'corrected (device in the loop)':>32}")
    for r in rows:
        dv, u, c = r["wind_deviation_mps"], r["uncorrected_m"], r["corrected_m"]
        print(f"{'—' if dv is None else f'{dv:+.0f}':>8} {u:>10,.1f} m {c:>30,.1f} m")
    t = result.timing
    if t["mode"] == "lockstep":
        print(
            f"{t['samples']} device samples ({t['held_samples']} steps held after its END), "
            f"{t['wall_s']:.2f} s; host step p99 {t['host_step_ms']['p99']:.3f} ms"
        )
    else:
        e = t["period_error_ms"]
        rate = 1e3 / t["period_ms"]
        print(
            f"{t['ticks']} ticks at {rate:g} Hz x{t['speed']:g}: period error p50 "
            f"{e['p50']:.3f} / p99 {e['p99']:.3f} / max {e['max']:.3f} ms"
        )
        print(f"{t['deadline_misses']} missed deadlines, {t['late_samples']} late samples")
