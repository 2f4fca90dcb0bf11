"""The study's analog path, modelled: the unit puts f_m out on its DAC as a
voltage, the real-time I/O board's ADC reads it back, and the loop gets it one
sample late. What the link costs is then measured in the HIL loop (the manual,
"Hardware in the loop").

The unit: the Due's 12-bit DAC, whose output spans about 1/6 to 5/6 of 3.3 V;
f_m from `offset_m` to `offset_m + span_m` maps onto its codes (the pushed
parameters analog_offset_m and analog_span_m; the unit reports each sample's
code). The I/O board (assumed, not measured: the study does not publish its
board): a 12-bit ADC over 0-3.3 V with Gaussian noise of `noise_lsb` codes (σ),
read at the sample instant, so it sees the value the DAC was set to one sample
before. The host turns the code back into metres with the nominal DAC map.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from sim import FlightConfig, simulate
from sim.bounds import ANALOG_SPAN_M

from .spec import DAC_TOP, dac_code

SUPPLY_V = 3.3
DAC_LOW_V = SUPPLY_V / 6  # the Due DAC's output range (SAM3X datasheet: 1/6 to 5/6 VDDANA)
DAC_HIGH_V = SUPPLY_V * 5 / 6
ADC_RANGE_V = 3.3  # assumed I/O board input range
ADC_BITS = 12
ADC_NOISE_LSB = 0.5  # assumed σ, in ADC codes
ADC_TOP = (1 << ADC_BITS) - 1
SPAN_MARGIN = 1.1  # the span over the flight's largest slant range: nothing clips


def span_for(config: FlightConfig) -> float:
    """The analog span the host pushes for `config`'s reference flight: 1.1 × an
    upper bound of its slant range f (x grows to the range, y to the apogee, so f
    ≤ hypot(range, apogee)), rounded up to 10 m."""
    flight = simulate(config.reference())
    span = 10.0 * math.ceil(SPAN_MARGIN * math.hypot(flight.range_m, flight.apogee_m) / 10.0)
    return min(span, ANALOG_SPAN_M.high)  # (the bound is above every allowed flight)


@dataclass(frozen=True)
class AnalogLink:
    span_m: float  # f_m over the DAC's full code range
    offset_m: float = 0.0  # f_m at DAC code 0
    noise_lsb: float = ADC_NOISE_LSB
    delay_samples: int = 1
    seed: int = 0

    def __post_init__(self) -> None:
        if not ANALOG_SPAN_M.accepts(self.span_m):
            raise ValueError(f"span_m: {ANALOG_SPAN_M.refusal(f'{self.span_m:g}')}")
        if not self.noise_lsb >= 0:
            raise ValueError(f"noise_lsb: must be ≥ 0, got {self.noise_lsb}")
        if self.delay_samples < 0:
            raise ValueError(f"delay_samples: must be ≥ 0, got {self.delay_samples}")

    def dac_code(self, f_m: float) -> int:
        """As the unit computes it (outside the span: clipped, as a DAC does)."""
        return dac_code(f_m, self.offset_m, self.span_m)

    @staticmethod
    def dac_volts(code: int) -> float:
        return DAC_LOW_V + code / DAC_TOP * (DAC_HIGH_V - DAC_LOW_V)

    @staticmethod
    def adc_code(volts: float, noise_codes: float = 0.0) -> int:
        code = round(volts / ADC_RANGE_V * ADC_TOP + noise_codes)
        return min(max(code, 0), ADC_TOP)

    def metres(self, adc_code: int) -> float:
        """The host's reading: ADC code → volts → the nominal DAC map back to metres."""
        volts = adc_code / ADC_TOP * ADC_RANGE_V
        fraction = (volts - DAC_LOW_V) / (DAC_HIGH_V - DAC_LOW_V)
        return self.offset_m + fraction * self.span_m

    def code_channel(self) -> Callable[[int], float]:
        """A fresh link: call it with each sample's DAC code (the unit's SAMPLE
        dac_code), in order; it returns what the loop reads at that sample (before
        the first sample arrives, the DAC is at code 0)."""
        rng = np.random.default_rng(self.seed)
        line = deque([self.dac_volts(0)] * self.delay_samples)

        def read(code: int) -> float:
            line.append(self.dac_volts(code))
            noise = float(rng.normal(0.0, self.noise_lsb)) if self.noise_lsb > 0 else 0.0
            return self.metres(self.adc_code(line.popleft(), noise))

        return read

    def channel(self) -> Callable[[float], float]:
        """As code_channel, given f_m: the code computed here as the unit does."""
        read = self.code_channel()
        return lambda f_m: read(self.dac_code(f_m))
