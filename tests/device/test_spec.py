import math

from device import codegen, spec
from sim import FlightConfig, Vehicle, bounds


def test_generated_header_is_current():
    assert codegen.HEADER.read_text() == codegen.render(), (
        "device/firmware/core/protocol_generated.h is stale: run `python -m device.codegen`"
    )


def test_protocol_doc_tables_are_current():
    assert codegen.DOC.read_text() == codegen._doc_with_tables(codegen.DOC.read_text())
    assert codegen.main(["--check"]) == 0


def test_check_mode_reports_a_stale_header(tmp_path, monkeypatch):
    stale = tmp_path / "protocol_generated.h"
    current = f"kProtocolVersion = {spec.PROTOCOL_VERSION};"
    assert current in codegen.render()
    stale.write_text(codegen.render().replace(current, "kProtocolVersion = 99;"))
    monkeypatch.setattr(codegen, "HEADER", stale)
    assert codegen.main(["--check"]) == 1
    monkeypatch.setattr(codegen, "HEADER", codegen.HEADER)


def test_parameter_defaults_and_bounds_come_from_sim():
    vehicle, config = Vehicle(), FlightConfig()
    table = {p.name: p for p in spec.PARAMETERS}
    for name in ("mass_kg", "fuel_mass_kg", "thrust_n", "caliber_m", "drag_coefficient"):
        assert table[name].default == getattr(vehicle, name)
    assert table["pitch_rad"].default == config.pitch_rad
    # The bounds are sim.bounds', the one definition the API and the CLI read too.
    same_as = {"reference_wind_mps": "wind_mps", "target_range_m": "range_m"}
    for p in spec.PARAMETERS:
        bound = bounds.BOUNDS[same_as.get(p.name, p.name)]
        assert p.maximum == bound.high, p.name
        if p.name == "target_range_m":  # 0 is "not set", else the range's bounds
            assert (p.minimum, p.min_inclusive) == (0.0, True)
            continue
        assert (p.minimum, p.min_inclusive, p.max_inclusive) == (
            bound.low,
            not bound.low_open,
            not bound.high_open,
        ), p.name
    pitch = table["pitch_rad"]
    assert not pitch.accepts(math.radians(0.99)) and not pitch.accepts(math.radians(85.01))
    assert pitch.accepts(0.785)
    assert not table["mass_kg"].accepts(float("nan"))


def test_table_crc_covers_the_definition():
    assert __import__("zlib").crc32(spec.canonical_definition()) == spec.TABLE_CRC32
    assert b"drag_coefficient" in spec.canonical_definition()


def test_every_body_fits_the_declared_maximum():
    assert max(spec.body_size(m) for m in spec.MESSAGES) <= spec.MAX_BODY


def test_firmware_density_polynomial_matches_the_atmosphere():
    from sim.atmosphere import density

    lo, hi = spec.DENSITY_FIT_LOW_M, spec.DENSITY_FIT_HIGH_M
    worst = max(
        abs(spec.density_fit(y) / density(y) - 1.0)
        for y in (lo + (hi - lo) * i / 20_000 for i in range(20_000))
    )
    assert worst < 1e-10
