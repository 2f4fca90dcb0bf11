"""The Cortex-M3 build: its size and the instruction count of one RM step are
reported by `make -C device/firmware size icount`; these tests keep both working."""

import math
import re
import subprocess

import pytest

from device.emulator import FIRMWARE
from device.spec import PARAMETERS
from sim import FlightConfig, fly_reference

pytestmark = pytest.mark.firmware


def make(*targets: str) -> str:
    proc = subprocess.run(
        ["make", "-C", str(FIRMWARE), "--no-print-directory", *targets],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    return proc.stdout


def test_size_report_and_no_heap():
    out = make("size")
    text, _data, bss = (int(v) for v in re.search(r"\n\s*(\d+)\s+(\d+)\s+(\d+)", out).groups())
    # The budget: 64 KB of code, 24 KB of RAM (the Due has 96 KB, an ESP32 320 KB); the
    # three tables take ~18 KB of it (two sets, the stored record, a block's bytes, the
    # RM's pieces and wind), and the table's 377 definitions ~15 KB of the code.
    assert 0 < text < 64 * 1024 and bss < 24 * 1024
    linked = (FIRMWARE / "build" / "qemu" / "ocs-device.map").read_text()
    assert not re.search(r"\b_?malloc(_r)?\b|\b_sbrk\b", linked), "the firmware must not allocate"


def test_instruction_count_of_one_rm_step_is_measured_for_both_wind_models():
    out = make("icount")
    period = next(p.default for p in PARAMETERS if p.name == "sample_period_s")
    for label, model in (("", "study"), ("relative_", "relative")):
        match = re.search(rf"\b{label}rm_steps=(\d+) {label}rm_step_instructions=(\d+)", out)
        assert match, out
        steps, instructions = (int(g) for g in match.groups())
        # The table's default flight, one step a period until the one that lands.
        landing = fly_reference(FlightConfig(wind_model=model)).landing_time_s
        assert steps == math.floor(landing / period)
        assert instructions > 1_000
    # The hot high site with the forecast profile (bench_main.cpp): the flight the
    # host's model flies, step for step.
    match = re.search(r"\bweather_rm_steps=(\d+) weather_rm_step_instructions=(\d+)", out)
    assert match, out
    from sim import Site, WindProfile

    weather = FlightConfig(
        site=Site(site_altitude_m=2_500.0, ground_temperature_c=35.0, ground_pressure_hpa=765.0),
        wind_profile=WindProfile(
            altitudes_m=(0, 300, 1000, 2000, 3000, 4500), winds_mps=(6, 8, 11, 13, 14, 12)
        ),
    )
    assert int(match.group(1)) == math.floor(fly_reference(weather).landing_time_s / period)
