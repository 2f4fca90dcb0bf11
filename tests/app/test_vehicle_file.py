"""Vehicle files with curves: `thrust_curve = "FILE.eng"` and `drag_curve =
"FILE.csv"` relative to the TOML, the 0.5 % propellant rule, a curve replacing its
constants, and every bad file as one line naming the file and the line."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from app.errors import InputError
from app.resources import EXAMPLES_DIR as EXAMPLES
from app.vehicle_file import load_vehicle, vehicle_toml
from sim import FlightConfig, Vehicle, simulate

EXAMPLE = EXAMPLES / "rocket-with-curves.toml"


@pytest.fixture
def folder(tmp_path):
    """A copy of the example vehicle and its curve files, to break on purpose."""
    for name in ("rocket-with-curves.toml", "m122-shaped.eng", "cd-122mm.csv"):
        shutil.copy(EXAMPLES / name, tmp_path / name)
    return tmp_path


def edit(folder: Path, name: str, old: str, new: str) -> Path:
    path = folder / name
    text = path.read_text()
    assert old in text
    path.write_text(text.replace(old, new))
    return folder / "rocket-with-curves.toml"


def test_the_example_vehicle_reads_its_curves_relative_to_itself():
    vehicle = load_vehicle(EXAMPLE)
    assert vehicle.thrust_curve.times_s[:2] == (0.0, 0.02)  # (0, 0) prepended
    assert vehicle.thrust_curve.times_s[-1] == 1.75
    assert vehicle.drag_curve.mach[-1] == 3.0 and vehicle.drag_curve.drag_coefficients[0] == 0.3
    assert (vehicle.thrust_n, vehicle.burn_time_s, vehicle.drag_coefficient) == (None, None, None)
    # Its drag_form_factor is the calibration: the study's flight lands at 11,740 m.
    assert simulate(FlightConfig(vehicle=vehicle)).range_m == pytest.approx(11_740.0, abs=0.5)


def test_a_constant_pair_of_files_is_the_default_vehicle(tmp_path):
    (tmp_path / "c.eng").write_text("CONST 122 1800 P 20.5 32 OCS\n0 23600\n1.67 23600\n")
    (tmp_path / "c.csv").write_text("0.5,0.9901874\n")
    (tmp_path / "v.toml").write_text('thrust_curve = "c.eng"\ndrag_curve = "c.csv"\n')
    vehicle = load_vehicle(tmp_path / "v.toml")
    curves, default = (simulate(FlightConfig(vehicle=v)).range_m for v in (vehicle, Vehicle()))
    assert curves == pytest.approx(default, abs=1.0)


def test_what_ocsbench_vehicle_writes_reads_back_unchanged(tmp_path):
    vehicle = load_vehicle(EXAMPLE)
    path = tmp_path / "written.toml"
    path.write_text(vehicle_toml(vehicle))  # the curves as inline tables of numbers
    assert load_vehicle(path) == vehicle


ENG, CSV, TOML = "m122-shaped.eng", "cd-122mm.csv", "rocket-with-curves.toml"


@pytest.mark.parametrize(
    ("name", "old", "new", "message"),
    [
        (ENG, "0.60 24669", "0.10 24669", f"{ENG}: line 9: time 0.1 s is not after 0.2 s"),
        (ENG, "1.00 24155", "1.00 -24155", f"{ENG}: line 10: time and thrust must be >= 0"),
        (ENG, "1.40 23128", "1.40 lots", f"{ENG}: line 11: expected a time and a thrust"),
        (
            ENG,
            "P      20.5",
            "P      21.0",
            f"{ENG}: the propellant mass 21 kg disagrees with the vehicle's fuel_mass_kg 20.5 kg",
        ),
        (CSV, "1.1,0.52", "0.95,0.52", f"{CSV}: line 11: Mach 0.95 is not above 1"),
        (CSV, "2.0,0.40", "2.0,zero", f"{CSV}: line 14: expected Mach,Cd"),
        (TOML, '"m122-shaped.eng"', '"missing.eng"', "thrust_curve: no such file"),
        (
            TOML,
            "fuel_mass_kg = 20.5",
            "fuel_mass_kg = 20.5\nthrust_n = 23600.0",
            "thrust_n: must be absent with a thrust_curve",
        ),
        (
            TOML,
            "drag_form_factor = 2.4242008",
            "drag_coefficient = 0.99",
            "drag_coefficient: must be absent with a drag_curve",
        ),
        (
            TOML,
            "drag_form_factor = 2.4242008",
            "drag_form_factor = 0",
            "drag_form_factor: must be in [0.1, 10] (got 0)",
        ),
    ],
)
def test_a_bad_curve_or_vehicle_is_one_line_naming_the_file(folder, name, old, new, message):
    with pytest.raises(InputError) as info:
        load_vehicle(edit(folder, name, old, new))
    assert message in str(info.value) and "\n" not in str(info.value)


def test_a_propellant_within_half_a_percent_is_accepted(folder):
    # 20.6 kg is 0.49 % above 20.5 kg; 20.61 kg would be 0.54 %.
    vehicle = load_vehicle(edit(folder, "m122-shaped.eng", "P      20.5", "P      20.6"))
    assert vehicle.fuel_mass_kg == 20.5  # the vehicle's mass law uses its own figure
    with pytest.raises(InputError, match="disagrees"):
        load_vehicle(edit(folder, "m122-shaped.eng", "P      20.6", "P      20.61"))


def test_a_curve_file_larger_than_the_bound_is_not_read(folder):
    (folder / "cd-122mm.csv").write_text("0.5,0.4\n" * 10_000)
    with pytest.raises(InputError, match="larger than 64 KB"):
        load_vehicle(folder / "rocket-with-curves.toml")


def test_a_file_naming_the_retired_rigid_body_fields_is_read_with_one_warning(folder, caplog):
    """An earlier version wrote inertias and a spin rate the point-mass model never read:
    such a file flies as it did, and says once which lines to delete."""
    path = folder / "rocket-with-curves.toml"
    before = load_vehicle(path)
    path.write_text(
        path.read_text()
        + "inertia_launch_kgm2 = [0.1499, 41.58, 41.58]\nspin_rate_radps = [37.0, 0.0, 0.0]\n"
    )
    with caplog.at_level("WARNING", logger="app.vehicle_file"):
        assert load_vehicle(path) == before
        assert load_vehicle(path) == before  # (read again: no second warning)
    assert [r.getMessage() for r in caplog.records] == [
        f"{path}: warning: inertia_launch_kgm2, spin_rate_radps: no longer read (rigid-body "
        "data the point-mass model never used); delete them"
    ]


def test_a_stored_vehicle_with_the_retired_fields_is_read_without_them():
    stored = {**Vehicle().model_dump(), "inertia_burnout_kgm2": [0.1238, 33.83, 33.83]}
    assert Vehicle(**stored) == Vehicle()
    assert not any("inertia" in name or "spin" in name for name in Vehicle.model_fields)
