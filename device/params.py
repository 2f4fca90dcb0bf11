"""From a flight configuration (sim) to the device's parameter block, and back."""

from __future__ import annotations

from sim import WIND_MODELS, FlightConfig

from .analog import span_for
from .spec import PARAMETERS, block_crc32

DEFAULT_SAMPLE_PERIOD_S = 0.01


def parameters_for(
    config: FlightConfig,
    *,
    target_range_m: float = 0.0,
    sample_period_s: float = DEFAULT_SAMPLE_PERIOD_S,
    analog_offset_m: float = 0.0,
    analog_span_m: float | None = None,
) -> dict[str, float]:
    """The values the device's RM needs to fly `config`'s reference flight, by name,
    and its analog output's scale (`analog_span_m` None: `analog.span_for(config)`).

    The device receives every constant from here; it copies none.
    """
    reference = config.reference()
    vehicle = reference.vehicle  # the one the RM flies
    for curve in ("thrust_curve", "drag_curve"):
        if getattr(vehicle, curve) is not None:
            raise ValueError(f"{curve}: this unit's parameter table has no curve tables yet; "
                             "a vehicle with curves flies on the host only")  # fmt: skip
    burning = reference.motor().pieces[0]  # at the flight's charge temperature
    if analog_span_m is None:
        analog_span_m = span_for(config)
    values = {
        "pitch_rad": config.pitch_rad,
        "reference_wind_mps": config.effective_reference_wind_mps,
        "target_range_m": target_range_m,
        "sample_period_s": sample_period_s,
        "analog_offset_m": analog_offset_m,
        "analog_span_m": analog_span_m,
        "mass_kg": vehicle.mass_kg,
        "fuel_mass_kg": vehicle.fuel_mass_kg,
        "burn_time_s": burning.end_s,
        "thrust_n": burning.thrust_n,
        "caliber_m": vehicle.caliber_m,
        "launch_speed_mps": vehicle.launch_speed_mps,
        "drag_coefficient": vehicle.drag_coefficient,
        "reference_wind_model": WIND_MODELS.index(config.effective_reference_wind_model),
    }
    assert list(values) == [p.name for p in PARAMETERS], "device.spec and this map disagree"
    for p in PARAMETERS:
        if not p.accepts(values[p.name]):
            raise ValueError(f"{p.name}: {values[p.name]:g} is outside {p.allowed()}")
    return {name: float(value) for name, value in values.items()}


def crc_of(values: dict[str, float]) -> int:
    """CRC32 of a block given by name, in the table's index order. A block stored
    under an earlier table (other names: a push before a firmware update) is taken in
    its own order, which was that table's, so its CRC is the one the unit had."""
    names = [p.name for p in PARAMETERS]
    if set(values) == set(names):
        return block_crc32([values[name] for name in names])
    if list(values) in EARLIER_TABLES:
        return block_crc32(list(values.values()))
    raise ValueError(f"a block of {', '.join(values)}: not this table's parameters, nor an "
                     "earlier table's")  # fmt: skip


# The parameter names of earlier tables, in their order: blocks stored by an earlier
# version (its pushes) are read as they were. Version 3 before the wind-model code:
EARLIER_TABLES = ([p.name for p in PARAMETERS if p.name != "reference_wind_model"],)
