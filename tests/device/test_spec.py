import dataclasses
import math
import zlib

import pytest

from device import codegen, spec
from device.params import parameters_for
from sim import CALIBRATED_DRAG_COEFFICIENT, WIND_MODELS, FlightConfig, bounds


def test_generated_header_is_current():
    assert codegen.HEADER.read_text() == codegen.render(), (
        f"{codegen.HEADER} is stale: run `python -m device.codegen`"
    )


def test_protocol_doc_tables_are_current():
    assert codegen.DOC.read_text() == codegen._doc_with_tables(codegen.DOC.read_text())
    assert codegen.main(["--check"]) == 0


def test_check_mode_tells_a_current_header_from_a_stale_one(tmp_path, monkeypatch):
    header = tmp_path / "protocol_generated.h"
    header.write_text(codegen.render())
    monkeypatch.setattr(codegen, "HEADER", header)
    assert codegen.main(["--check"]) == 0
    current = f"kProtocolVersion = {spec.PROTOCOL_VERSION};"
    assert current in codegen.render()
    header.write_text(codegen.render().replace(current, "kProtocolVersion = 99;"))
    assert codegen.main(["--check"]) == 1


def test_the_earlier_table_is_protocol_4_with_the_same_parameters(monkeypatch):
    # Protocol 4 was this table without the activation counts (COMMIT_REPLY, STATUS_
    # REPLY) and the holder's bound: its stored record holds the same parameters, so
    # the firmware reads it.
    earlier = {
        msg: tuple(f for f in fields if f[0] != "activations")
        for msg, fields in spec.MESSAGES.items()
    }
    assert earlier != spec.MESSAGES
    monkeypatch.setattr(spec, "MESSAGES", earlier)
    constants = {k: v for k, v in spec.CONSTANTS.items() if k != "HOLDER_BOUND_S"}
    monkeypatch.setattr(spec, "CONSTANTS", constants)  # (stated since, not changed)
    monkeypatch.setattr(spec, "PROTOCOL_VERSION", 4)
    assert zlib.crc32(spec.canonical_definition()) == spec.EARLIER_TABLE_CRC32


# The study's Table 1 and calibration flight (model.md), as published.
STUDY = {
    "mass_kg": 66.0,
    "fuel_mass_kg": 20.5,
    "caliber_m": 0.122,
    "launch_speed_mps": 26.7,
    "pitch_rad": 0.785,
    "wind_points": 1,
    "wind_altitude_m[0]": 0.0,
    "wind_mps[0]": 10.0,
    # the standard atmosphere at sea level
    "site_altitude_m": 0.0,
    "ground_temperature_c": 15.0,
    "ground_pressure_hpa": 1013.25,
    # T0 = 23,600 N for 1.67 s: the motor's two points
    "thrust_points": 2,
    "thrust_time_s[0]": 0.0,
    "thrust_time_s[1]": 1.67,
    "thrust_n[0]": 23_600.0,
    "thrust_n[1]": 23_600.0,
}


def test_parameter_defaults_are_the_studys_vehicle_and_bounds_come_from_sim():
    table = {p.name: p for p in spec.PARAMETERS}
    for name, value in STUDY.items():
        assert table[name].default == value, name
    assert table["reference_wind_model"].default == WIND_MODELS.index("study")
    # The calibrated Cx is the drag table's one row, the rest of every column 0.
    assert (table["drag_points"].default, table["drag_cd[0]"].default) == (
        1,
        CALIBRATED_DRAG_COEFFICIENT,
    )
    assert table["drag_form_factor"].default == 1.0
    used = {*STUDY, "drag_mach[0]", "drag_cd[0]"}
    unused = [p for p in spec.PARAMETERS if p.table and p.name not in used]
    assert len(unused) == 6 * spec.CURVE_POINTS - 8 and all(p.default == 0.0 for p in unused)
    pitch = table["pitch_rad"]
    assert not pitch.accepts(math.radians(0.99)) and not pitch.accepts(math.radians(85.01))
    assert pitch.accepts(0.785)
    assert not table["mass_kg"].accepts(float("nan"))


def _edges(low: float, high: float) -> list[float]:
    """Each end of an interval, the nearest doubles beyond and inside it, the middle."""
    return [
        low,
        high,
        (low + high) / 2,
        math.nextafter(low, -math.inf),
        math.nextafter(low, math.inf),
        math.nextafter(high, math.inf),
        math.nextafter(high, -math.inf),
    ]


def test_the_unit_takes_what_sims_bounds_take_at_every_edge():
    """Behaviour, not the fields: at each bound's ends and one double beyond, a
    parameter accepts exactly what the model's bound accepts (sim.bounds, the one
    definition the API and the command line read too)."""
    columns = {name: bound for t in spec.TABLES for name, _, bound, _ in t.columns}
    compared = 0
    for p in spec.PARAMETERS:
        column = p.name.partition("[")[0]
        bound = columns.get(column) if p.table else bounds.BOUNDS.get(p.name)
        if bound is None:
            continue
        for value in _edges(bound.low, bound.high):
            # (the unit takes no subnormal value: the double next to 0 is one)
            expected = bound.accepts(value) and spec.is_normal(value)
            assert p.accepts(value) == expected, (p.name, value)
        compared += 1
    assert compared > 300  # every table entry and the launch's and vehicle's values


def test_the_parameters_sim_has_no_bound_for():
    table = {p.name: p for p in spec.PARAMETERS}
    # The target range: 0 (not set) or up to the range's maximum.
    target = table["target_range_m"]
    assert target.accepts(0.0) and target.accepts(bounds.RANGE_M.high)
    assert not target.accepts(math.nextafter(bounds.RANGE_M.high, math.inf))
    assert not target.accepts(-1.0)
    # The RM's wind model: one code a model, whole numbers only.
    code = table["reference_wind_model"]
    assert [code.accepts(float(i)) for i in range(len(WIND_MODELS))] == [True] * len(WIND_MODELS)
    assert not code.accepts(float(len(WIND_MODELS))) and not code.accepts(0.5)
    # A table's count: from its smallest curve (a constant motor is two points, a
    # constant Cd or wind one) up to the table's size, whole numbers.
    for name, least in (("thrust_points", 2), ("drag_points", 1), ("wind_points", 1)):
        count = table[name]
        assert count.accepts(least) and count.accepts(bounds.MAX_CURVE_POINTS), name
        assert not count.accepts(least - 1) and not count.accepts(least + 0.5), name
        assert not count.accepts(bounds.MAX_CURVE_POINTS + 1), name


def test_the_block_carries_the_reference_models_wind_model():
    for rocket, reference in (
        ("study", None),
        ("relative", None),
        ("study", "relative"),
        ("relative", "study"),
    ):
        config = FlightConfig(wind_model=rocket, reference_wind_model=reference)
        code = parameters_for(config)["reference_wind_model"]
        assert WIND_MODELS[int(code)] == (reference or rocket)


@pytest.mark.parametrize(
    ("name", "change"),
    [
        ("pitch_rad", {"high": 1.4}),
        ("mass_kg", {"low_open": True}),
        ("thrust_n[0]", {"default": 23_601.0}),
        ("reference_wind_model", {"integer": False}),
        ("caliber_m", {"unit": "mm"}),
    ],
)
def test_table_crc_changes_with_every_part_of_a_parameter(monkeypatch, name, change):
    before = spec.canonical_definition()

    def changed_one(p):
        if "default" in change:
            return dataclasses.replace(p, **change)
        return dataclasses.replace(p, bound=dataclasses.replace(p.bound, **change))

    changed = [changed_one(p) if p.name == name else p for p in spec.PARAMETERS]
    monkeypatch.setattr(spec, "PARAMETERS", changed)
    assert spec.canonical_definition() != before


def test_table_crc_changes_with_messages_and_constants(monkeypatch):
    before = spec.canonical_definition()
    monkeypatch.setitem(spec.CONSTANTS, "G0", 9.81)
    assert spec.canonical_definition() != before
    monkeypatch.undo()
    messages = dict(spec.MESSAGES)
    messages[spec.MsgType.STOP] = (*messages[spec.MsgType.STOP], ("extra", "u8"))
    monkeypatch.setattr(spec, "MESSAGES", messages)
    assert spec.canonical_definition() != before


def test_every_body_fits_the_declared_maximum():
    assert max(spec.body_size(m) for m in spec.MESSAGES) <= spec.MAX_BODY
