"""The analog link model against hand-computed cases, and what it costs in the loop."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import pytest

from device import spec
from device.analog import AnalogLink
from device.client import DeviceClient
from device.emulator import start_emulator
from device.params import parameters_for
from sim import FlightConfig

LINK = AnalogLink(span_m=4095.0, noise_lsb=0.0)  # 1 m per DAC code


def test_dac_codes_volts_and_clipping():
    assert LINK.dac_code(1000.4) == 1000 and LINK.dac_code(1000.6) == 1001
    assert LINK.dac_code(-5.0) == 0 and LINK.dac_code(5000.0) == 4095  # clipped
    assert LINK.dac_volts(0) == pytest.approx(0.55)  # 1/6 of 3.3 V
    assert LINK.dac_volts(4095) == pytest.approx(2.75)  # 5/6 of 3.3 V
    # 1000 codes of 2.2 V / 4095: 0.55 + 0.5372405 V
    assert LINK.dac_volts(1000) == pytest.approx(1.0872405, abs=1e-7)


def test_the_adc_reading_and_its_quantization():
    # 1.0872405 V of 3.3 V on 4095 codes: 1349.16 → 1349
    assert LINK.adc_code(1.0872405) == 1349
    # back: 1349 / 4095 × 3.3 = 1.0871062 V; (1.0871062 − 0.55) / 2.2 × 4095 = 999.75 m
    assert LINK.metres(1349) == pytest.approx(999.75, abs=0.01)
    # one ADC code is 3.3 / 2.2 = 1.5 DAC codes: 1.5 m here
    assert LINK.metres(1350) - LINK.metres(1349) == pytest.approx(1.5)
    assert LINK.adc_code(5.0) == 4095 and LINK.adc_code(-1.0) == 0


def test_the_loop_reads_each_value_one_sample_late():
    read = LINK.channel()
    first = read(1000.4)  # the DAC is still at code 0: 0.55 V → ADC 682 (682.5, to even)
    assert first == pytest.approx(LINK.metres(682)) and abs(first) < 1.0
    assert read(2000.0) == pytest.approx(999.75, abs=0.01)  # now the 1000.4 m sent before
    immediate = AnalogLink(span_m=4095.0, noise_lsb=0.0, delay_samples=0).channel()
    assert immediate(1000.4) == pytest.approx(999.75, abs=0.01)


def test_noise_is_seeded_and_about_its_sigma():
    noisy = AnalogLink(span_m=4095.0, noise_lsb=2.0, seed=3)
    a, b = noisy.channel(), noisy.channel()
    values_a = [a(2000.0) for _ in range(2000)][1:]
    assert values_a == [b(2000.0) for _ in range(2000)][1:]  # the same seed, the same noise
    spread = (sum((v - 2000) ** 2 for v in values_a) / len(values_a)) ** 0.5
    assert 2.0 < spread < 4.0  # σ 2 ADC codes of 1.5 m: 3 m (and the quantization)


def test_bad_link_values_are_refused_by_name():
    with pytest.raises(ValueError, match=r"span_m: must be in \(0, 1 000 000\] m \(got 0\)"):
        AnalogLink(span_m=0.0)
    with pytest.raises(ValueError, match="span_m: must be in"):  # (the unit's own bound)
        AnalogLink(span_m=2e6)
    with pytest.raises(ValueError, match="delay_samples"):
        AnalogLink(span_m=1.0, delay_samples=-1)


@pytest.mark.slow
def test_the_analog_path_costs_the_corrected_table2_metres_not_more():
    """The HIL Table 2 sweep with the analog link against the digital one: each
    corrected range a few metres short (one sample late, quantized), README."""
    with start_emulator("host", "tcp") as emu:
        runs = {}
        for flags in ((), ("--analog",)):
            proc = subprocess.run(
                [
                    sys.executable,
                    "-m",
                    "app.cli",
                    "hil",
                    "--port",
                    emu.url,
                    "--sweep",
                    "--json",
                    *flags,
                ],
                capture_output=True,
                text=True,
                timeout=300,
            )
            assert proc.returncode == 0, proc.stderr
            runs[bool(flags)] = json.loads(proc.stdout)
    assert runs[True]["link"]["kind"] == "analog" and runs[False]["link"] == {"kind": "digital"}
    for digital, analog in zip(runs[False]["rows"], runs[True]["rows"], strict=True):
        cost = digital["corrected_m"] - analog["corrected_m"]
        assert 1.0 < cost < 20.0, (digital, analog)
        assert analog["uncorrected_m"] == digital["uncorrected_m"]


def test_the_dac_code_rule_by_hand():
    # (f - offset) / span × 4095, rounded half up, clipped
    assert spec.dac_code(1000.0, 0.0, 4095.0) == 1000
    assert spec.dac_code(0.5, 0.0, 4095.0) == 1 and spec.dac_code(0.49, 0.0, 4095.0) == 0
    assert spec.dac_code(2.5, 0.0, 4095.0) == 3  # half up, not to even
    assert spec.dac_code(500.0, 1000.0, 4095.0) == 0 and spec.dac_code(9e9, 0.0, 1.0) == 4095
    assert spec.dac_code(math.nan, 0.0, 1.0) == 0
    assert spec.dac_code(6000.0, 2000.0, 8190.0) == 2000  # 4000 m of 8190 m: half the codes


@pytest.mark.parametrize("target", ["host", "qemu"])
def test_the_units_dac_codes_are_the_hosts(target):
    """Every SAMPLE's dac_code is spec.dac_code of its f_m with the pushed offset and
    span (the firmware's analog.h against the Python, on the Cortex-M3 too), clipped
    where the span is short of the flight."""
    values = parameters_for(FlightConfig(), analog_offset_m=500.0, analog_span_m=9000.0)
    with start_emulator(target, "tcp") as emu, DeviceClient(emu.url, timeout_s=2.0) as dev:
        assert dev.push(values).committed
        samples = list(dev.stream_reference())
    codes = [s.dac_code for s in samples]
    assert codes == [spec.dac_code(s.f_m, 500.0, 9000.0) for s in samples]
    assert codes[0] == 0 and max(codes) == 4095  # both clips
    assert len(set(codes)) > 2000  # and the codes between


def test_the_span_of_the_fastest_allowed_rocket_is_within_its_bound():
    """The vehicle rules' corner (ideal Δv near 2,000 m/s, a needle of low drag, a
    fast launch): its slant range is hundreds of km, and its block is still valid."""
    from sim import Vehicle

    needle = Vehicle(
        mass_kg=100,
        fuel_mass_kg=50,
        thrust_n=1990 * 50 / math.log(2) / 10,
        burn_time_s=10,
        caliber_m=0.01,
        drag_coefficient=0.05,
        launch_speed_mps=300,
    )
    values = parameters_for(FlightConfig(vehicle=needle, pitch_rad=0.785, wind_mps=0.0))
    assert (
        400_000
        < values["analog_span_m"]
        <= spec.PARAMETERS[spec.PARAM_INDEX["analog_span_m"]].maximum
    )
