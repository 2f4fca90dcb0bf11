"""How many samples a whole reference stream has: derived, not pinned."""

import math

from sim import FlightConfig, fly_reference


def rm_samples(config: FlightConfig | None = None, period_s: float = 0.01) -> int:
    """t = 0 and one a period until the last one before the RM's landing (the flight
    time from sim, the period the unit was given)."""
    flight = fly_reference(config or FlightConfig())
    return math.floor(flight.landing_time_s / period_s) + 1
