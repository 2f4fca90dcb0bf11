"""From a flight configuration (sim) to the device's parameter block, and back."""

from __future__ import annotations

import zlib

from sim import WIND_MODELS, FlightConfig
from sim.discrete import DEFAULT_PERIOD_S

from .analog import span_for
from .spec import CURVE_POINTS, PARAM_INDEX, PARAMETERS, TABLES, block_bytes, block_crc32


def parameters_for(
    config: FlightConfig,
    *,
    target_range_m: float = 0.0,
    sample_period_s: float = DEFAULT_PERIOD_S,
    analog_offset_m: float = 0.0,
    analog_span_m: float | None = None,
) -> dict[str, float]:
    """The values the device's RM needs to fly `config`'s reference flight, by name,
    and its analog output's scale (`analog_span_m` None: `analog.span_for(config)`).

    The device receives every constant from here; it copies none.
    """
    reference = config.reference()
    vehicle = reference.vehicle  # the one the RM flies
    if analog_span_m is None:
        analog_span_m = span_for(config)
    wind = config.reference_wind()  # the RM's: a constant is one row
    values = {
        "pitch_rad": config.pitch_rad,
        "target_range_m": target_range_m,
        "sample_period_s": sample_period_s,
        "analog_offset_m": analog_offset_m,
        "analog_span_m": analog_span_m,
        "mass_kg": vehicle.mass_kg,
        "fuel_mass_kg": vehicle.fuel_mass_kg,
        "caliber_m": vehicle.caliber_m,
        "launch_speed_mps": vehicle.launch_speed_mps,
        "drag_form_factor": vehicle.drag_form_factor if vehicle.drag_curve else 1.0,
        "reference_wind_model": WIND_MODELS.index(config.effective_reference_wind_model),
        **config.site.summary(),  # the standard atmosphere's values where none were given
        # the RM's motor at the flight's charge temperature, as the host's model flies it
        **_table("thrust_curve", *vehicle.thrust_points(reference.charge_temperature_c)),
        **_table("drag_curve", *_drag_points(vehicle)),
        **_table("reference_wind_profile", list(wind.altitudes_m), list(wind.winds_mps)),
    }
    if set(values) != set(PARAM_INDEX):  # (a maintainer's slip, not an input's)
        raise RuntimeError(
            f"device.spec's parameters and this map differ: "
            f"{sorted(set(values) ^ set(PARAM_INDEX))}"
        )
    for p in PARAMETERS:
        if not p.accepts(values[p.name]):
            raise ValueError(f"{p.name}: {values[p.name]:g} is outside {p.allowed()}")
    return {p.name: float(values[p.name]) for p in PARAMETERS}  # in the table's order


def _drag_points(vehicle) -> tuple[list[float], list[float]]:
    if vehicle.drag_curve is None:
        return [0.0], [vehicle.drag_coefficient]
    return list(vehicle.drag_curve.mach), list(vehicle.drag_curve.drag_coefficients)


def _table(name: str, *columns: list[float]) -> dict[str, float]:
    """A curve's parameters: its count, then each column padded with zeros."""
    table = next(t for t in TABLES if t.name == name)
    if not table.minimum_points <= len(columns[0]) <= CURVE_POINTS:
        raise ValueError(
            f"{name}: {len(columns[0])} points; the unit holds "
            f"{table.minimum_points} to {CURVE_POINTS}"
        )
    out = {table.count: float(len(columns[0]))}
    for (column, *_), values in zip(table.columns, columns, strict=True):
        padded = [*values, *[0.0] * (CURVE_POINTS - len(values))]
        out.update(zip(table.names(column), padded, strict=True))
    return out


def table_readback(values: dict[str, float]) -> dict[str, dict]:
    """Each curve of a block as the unit holds it: its points, the values, and the
    CRC32 of its parameters' bytes (count and columns, in the block's order): what
    a push shows of a table without listing 120 numbers."""
    out = {}
    for table in TABLES:
        names = [table.count] + [n for column, *_ in table.columns for n in table.names(column)]
        if not all(name in values for name in names):
            continue  # a block of an earlier table
        points = int(values[table.count])
        out[table.name] = {
            "points": points,
            "crc32": zlib.crc32(block_bytes([values[n] for n in names])),
            **{
                column: [values[n] for n in table.names(column)[:points]]
                for column, *_ in table.columns
            },
        }
    return out


def crc_of(values: dict[str, float]) -> int:
    """CRC32 of a block given by name, in the table's index order. A block stored
    under an earlier table (other names: a push before a firmware update) is taken in
    its own order, which was that table's, so its CRC is the one the unit had."""
    names = [p.name for p in PARAMETERS]
    if set(values) == set(names):
        return block_crc32([values[name] for name in names])
    if list(values) in EARLIER_TABLES:
        return block_crc32(list(values.values()))
    raise ValueError(
        f"a block of {', '.join(values)}: not this table's parameters, nor an earlier table's"
    )


# The parameter names of earlier tables, in their order: blocks stored by an earlier
# version (its pushes) are read as they were. Before the site and the wind profile,
# before the curve tables, and before that the wind-model code:
_BEFORE_CURVES = [
    "pitch_rad",
    "reference_wind_mps",
    "target_range_m",
    "sample_period_s",
    "analog_offset_m",
    "analog_span_m",
    "mass_kg",
    "fuel_mass_kg",
    "burn_time_s",
    "thrust_n",
    "caliber_m",
    "launch_speed_mps",
    "drag_coefficient",
    "reference_wind_model",
]
# (protocol 4's, as it was: history, not derived from today's table, which may change)
_BEFORE_WEATHER = [
    "pitch_rad",
    "reference_wind_mps",
    "target_range_m",
    "sample_period_s",
    "analog_offset_m",
    "analog_span_m",
    "mass_kg",
    "fuel_mass_kg",
    "caliber_m",
    "launch_speed_mps",
    "drag_form_factor",
    "reference_wind_model",
    "thrust_points",
    *(f"thrust_time_s[{i}]" for i in range(60)),
    *(f"thrust_n[{i}]" for i in range(60)),
    "drag_points",
    *(f"drag_mach[{i}]" for i in range(60)),
    *(f"drag_cd[{i}]" for i in range(60)),
]
EARLIER_TABLES = (_BEFORE_WEATHER, _BEFORE_CURVES, _BEFORE_CURVES[:-1])
