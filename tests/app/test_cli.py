"""The `ocsbench` contract: JSON fields, exit statuses, one-line errors."""

from __future__ import annotations

import csv
import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from app.cli import main
from app.resources import EXAMPLES_DIR
from sim import CALIBRATED_DRAG_COEFFICIENT, Vehicle


def run(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def run_json(capsys, *argv: str) -> dict:
    code, out, err = run(capsys, *argv, "--json")
    assert code == 0, err
    return json.loads(out)


def test_vehicle_json_is_the_default_vehicle(capsys):
    assert Vehicle.model_validate(run_json(capsys, "vehicle")) == Vehicle()


def test_vehicle_toml_round_trips_through_vehicle_option(capsys, tmp_path):
    code, out, _ = run(capsys, "vehicle")
    assert code == 0
    path = tmp_path / "rocket.toml"
    path.write_text(out.replace("mass_kg = 66.0", "mass_kg = 70.0"))
    loaded = run_json(capsys, "vehicle", "--vehicle", str(path))
    assert loaded["mass_kg"] == 70.0
    assert loaded["drag_coefficient"] == CALIBRATED_DRAG_COEFFICIENT


def test_simulate_json_has_the_contract_fields_and_defaults(capsys):
    data = run_json(capsys, "simulate")
    for key in ("range_m", "flight_time_s", "apogee_m", "max_speed_mps", "drag_coefficient"):
        assert isinstance(data[key], float)
    assert (data["pitch_rad"], data["wind_mps"], data["reference_wind_mps"]) == (0.785, 10.0, 10.0)
    assert data["correction"] is False
    assert data["range_m"] == pytest.approx(11_740.0, abs=1.0)


def test_simulate_with_correction_and_a_reference_wind(capsys):
    args = ("simulate", "--wind", "22", "--reference-wind", "10")
    open_loop = run_json(capsys, *args)
    closed = run_json(capsys, *args, "--correction")
    assert closed["correction"] is True and closed["reference_wind_mps"] == 10.0
    assert abs(closed["range_m"] - 11_740) < abs(open_loop["range_m"] - 11_740)


def test_the_wind_models_are_chosen_and_said(capsys):
    data = run_json(capsys, "simulate", "--wind-model", "relative")
    assert (data["wind_model"], data["reference_wind_model"]) == ("relative", "relative")
    mixed = run_json(
        capsys,
        "simulate",
        "--wind",
        "22",
        "--reference-wind",
        "10",
        "--correction",
        "--wind-model",
        "relative",
        "--reference-wind-model",
        "study",
    )
    assert (mixed["wind_model"], mixed["reference_wind_model"]) == ("relative", "study")
    assert mixed["reference_range_m"] == pytest.approx(11_740.0, abs=1.0)  # the study's RM
    table = run_json(capsys, "table2", "--wind-model", "relative")
    assert (table["wind_model"], table["reference_wind_model"]) == ("relative", "relative")
    assert table["rows"][4]["uncorrected_m"] < 11_500  # weathercocked into the headwind
    pitch = run_json(
        capsys,
        "pitch",
        "--range",
        "11000",
        "--wind",
        "10",
        "--wind-model",
        "relative",
        "--reference-wind-model",
        "study",
    )
    assert (pitch["wind_model"], pitch["reference_wind_model"]) == ("relative", "study")


def test_calibrate_under_the_relative_model_hits_the_published_flight(capsys):
    data = run_json(capsys, "calibrate", "--wind-model", "relative")
    assert data["wind_model"] == "relative" and data["range_m"] == pytest.approx(11_740.0, abs=1e-3)
    # Weathercocking into the headwind costs range: less drag makes up for it.
    assert data["vehicle_drag_coefficient"] == CALIBRATED_DRAG_COEFFICIENT
    assert data["drag_coefficient"] < CALIBRATED_DRAG_COEFFICIENT
    code, out, _ = run(capsys, "calibrate", "--wind-model", "relative")
    assert code == 0 and "until it is in a vehicle file" in out


def test_model_error_reports_every_case_and_plots(capsys, tmp_path):
    plot = tmp_path / "model-error.png"
    data = run_json(capsys, "model-error", "--plot", str(plot))
    cases = {
        (
            c["rocket_wind_model"],
            c["reference_wind_model"],
            c["rocket_drag_coefficient"] == c["reference_drag_coefficient"],
        ): c
        for c in data["cases"]
    }
    bench = cases[("study", "study", True)]
    assert bench["removed"] > 0.8 and bench["reference_range_m"] == pytest.approx(11_740, abs=1)
    assert cases[("relative", "study", False)]["corrected_rms_m"] > 2 * bench["corrected_rms_m"]
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_pitch_in_degrees_equals_pitch_in_radians(capsys):
    deg = run_json(capsys, "simulate", "--pitch-deg", "40")
    rad = run_json(capsys, "simulate", "--pitch", str(math.radians(40)))
    assert deg["range_m"] == pytest.approx(rad["range_m"], abs=1e-6)


def test_simulate_csv_writes_the_time_series(capsys, tmp_path):
    path = tmp_path / "flight.csv"
    data = run_json(capsys, "simulate", "--correction", "--wind", "16", "--csv", str(path))
    with path.open() as handle:
        rows = list(csv.DictReader(handle))
    assert list(rows[0]) == [
        "t_s",
        "x_m",
        "y_m",
        "v_mps",
        "gamma_rad",
        "alpha_rad",
        "x_reference_m",
        "y_reference_m",
        "f_rocket_m",
        "f_reference_m",
        "delta_m",
    ]
    assert float(rows[1]["t_s"]) == pytest.approx(0.01)
    assert float(rows[-1]["x_m"]) == pytest.approx(data["range_m"], rel=1e-8)


def test_table2_json_rows(capsys):
    data = run_json(capsys, "table2")
    assert (data["reference_wind_mps"], data["pitch_rad"]) == (10.0, 0.785)
    assert data["drag_coefficient"] == CALIBRATED_DRAG_COEFFICIENT
    assert [r["wind_deviation_mps"] for r in data["rows"]] == [-12, -9, -6, -3, 0, 3, 6, 9, 12]
    for row in data["rows"]:
        assert abs(row["corrected_m"] - row["paper_corrected_m"]) <= 50.0


def test_table2_text_and_plot(capsys, tmp_path):
    path = tmp_path / "table2.png"
    code, out, _ = run(capsys, "table2", "--plot", str(path))
    assert code == 0
    assert "spread with correction: paper 105 m" in out
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert path.stat().st_size > 10_000


def test_pitch_json(capsys):
    data = run_json(capsys, "pitch", "--range", "11000", "--wind", "10")
    assert set(data) >= {"pitch_rad", "pitch_deg", "range_m", "max_range_m"}
    assert data["range_m"] == pytest.approx(11_000.0, abs=1.0)
    assert data["pitch_deg"] == pytest.approx(math.degrees(data["pitch_rad"]))


def test_calibrate_json_finds_the_shipped_coefficient(capsys):
    data = run_json(capsys, "calibrate")
    assert data["drag_coefficient"] == pytest.approx(CALIBRATED_DRAG_COEFFICIENT, rel=1e-6)
    assert data["range_m"] == pytest.approx(11_740.0, abs=1e-3)


def test_calibrate_fits_a_drag_curves_form_factor_and_simulate_says_what_flew(capsys):
    example = str(EXAMPLES_DIR / "rocket-with-curves.toml")
    data = run_json(capsys, "calibrate", "--vehicle", example)
    assert "drag_coefficient" not in data and data["range_m"] == pytest.approx(11_740.0, abs=1e-2)
    assert data["drag_form_factor"] == pytest.approx(data["vehicle_drag_form_factor"], abs=1e-6)
    flown = run_json(capsys, "simulate", "--vehicle", example, "--charge-temperature-c", "35")
    assert (flown["thrust_curve"], flown["drag_curve"], flown["drag_coefficient"]) == (
        True,
        True,
        None,
    )
    assert flown["charge_temperature_c"] == 35.0
    assert flown["burnout_s"] == pytest.approx(1.75 / 1.06)


@pytest.mark.slow
def test_bench_json_reports_the_contract_keys(capsys):
    data = run_json(capsys, "bench", "--repeat", "1", "--realtime-s", "0.5")
    for key in (
        "closed_loop_flight_ms",
        "table2_sweep_ms",
        "api_simulate_ms",
        "api_pitch_ms",
        "stream_updates_per_s",
        "hil_sweep_s",
        "realtime_100hz_p99_ms",
        "realtime_1khz_p99_ms",
        "montecarlo_10k_s",
        "tune_default_s",
    ):
        assert data[key] > 0.0
    assert data["stream_clients"] == 10


def _toml(tmp_path: Path, text: str) -> str:
    path = tmp_path / "v.toml"
    path.write_text(text)
    return str(path)


BAD_INPUT = [
    (("pitch", "--range", "40000", "--wind", "10"), "--range: 40000 m is beyond reach"),
    (
        ("simulate", "--pitch", "1.6"),
        "--pitch: must be in [0.017453292519943295, 1.4835298641951802] rad (got 1.6)",
    ),
    (
        ("simulate", "--pitch", "0"),
        "--pitch: must be in [0.017453292519943295, 1.4835298641951802] rad (got 0)",
    ),
    (("simulate", "--pitch-deg", "95"), "--pitch-deg: must be in [1, 85] deg"),
    (("simulate", "--wind", "abc"), "argument --wind: 'abc' is not a number"),
    (("simulate", "--wind", "nan"), "argument --wind: 'nan' is not a finite number"),
    (("simulate", "--wind", "45"), "--wind: must be in [-30, 30] m/s (got 45)"),
    (("simulate", "--pitch", "0.7", "--pitch-deg", "40"), "not allowed with argument"),
    (("simulate", "--vehicle", "/no/such.toml"), "--vehicle: no such file"),
    (("pitch", "--range", "1000"), "--wind: the reference wind is needed"),
    (("bench", "--repeat", "0"), "argument --repeat: must be in [1, 10000] (got 0)"),
    (("calibrate", "--target-range", "-5"), "--target-range: must be in [100, 100 000] m (got -5)"),
    (("table2", "--plot", "out.jpg"), "--plot: the file must end in .png"),
    (
        ("simulate", "--wind-model", "weathercock"),
        "argument --wind-model: invalid choice: 'weathercock' (choose from 'study', 'relative')",
    ),
    (("montecarlo", "--reference-wind-model", "x"), "argument --reference-wind-model: invalid"),
    (("calibrate", "--reference-wind-model", "study"), "unrecognized arguments"),
]


@pytest.mark.parametrize(("argv", "message"), BAD_INPUT)
def test_bad_input_is_one_line_and_exit_status_2(capsys, argv, message):
    code, out, err = run_or_exit(capsys, *argv)
    assert code == 2
    assert out == ""
    assert message in err
    assert err.count("\n") == 1 and "Traceback" not in err


BAD_VEHICLES = [
    (
        "mass_kg = -3.0\n",
        "vehicle.mass_kg: must be in [0.1, 2000] kg (got -3.0)",
    ),
    ("fuel_mass_kg = 80.0\n", "vehicle: fuel_mass_kg: must be less than mass_kg (66 kg), got 80"),
    ("wingspan_m = 1.0\n", "vehicle.wingspan_m: unknown field"),
    ('thrust_n = "big"\n', "vehicle.thrust_n: input should be a valid number"),
    ("mass_kg = = 3\n", "is not valid TOML"),
    ('mass_kg = "66"\n', "vehicle.mass_kg: input should be a valid number (got '66')"),
    ("mass_kg = true\n", "vehicle.mass_kg: input should be a valid number (got True)"),
]


@pytest.mark.parametrize(("text", "message"), BAD_VEHICLES)
def test_bad_vehicle_files_name_the_field(capsys, tmp_path, text, message):
    for command in ("simulate", "table2", "pitch --range 9000 --wind 0", "vehicle"):
        code, _, err = run_or_exit(capsys, *command.split(), "--vehicle", _toml(tmp_path, text))
        assert code == 2, command
        assert message in err, err
        assert err.count("\n") == 1


def run_or_exit(capsys, *argv: str) -> tuple[int, str, str]:
    try:
        code = main(list(argv))
    except SystemExit as exc:  # argparse's own errors
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def test_console_script_prints_no_traceback_on_bad_input():
    exe = shutil.which("ocsbench", path=str(Path(sys.executable).parent))
    assert exe, "the ocsbench console script is installed with the project"
    proc = subprocess.run(
        [exe, "simulate", "--wind", "x", "--json"], capture_output=True, text=True, timeout=60
    )
    assert proc.returncode == 2
    assert proc.stderr == "ocsbench simulate: error: argument --wind: 'x' is not a number\n"
    assert proc.stdout == ""


def test_montecarlo_json(capsys):
    data = run_json(capsys, "montecarlo", "--flights", "300", "--seed", "4", "--workers", "1")
    assert data["flights"] == 300 and data["dispersion"]["seed"] == 4
    assert data["corrected"]["std_m"] < data["uncorrected"]["std_m"]
    assert len(data["histogram_edges_m"]) == len(data["corrected_counts"]) + 1


def test_montecarlo_plot(capsys, tmp_path):
    path = tmp_path / "mc.png"
    code, _, _ = run(
        capsys, "montecarlo", "--flights", "200", "--workers", "1", "--plot", str(path)
    )
    assert code == 0 and path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_montecarlo_bad_input_is_one_line(capsys):
    code, _, err = run_or_exit(capsys, "montecarlo", "--wind-sigma", "40")
    assert code == 2 and "--wind-sigma: must be in [0, 15] m/s (got 40)" in err


@pytest.mark.parametrize(
    "argv",
    [
        ("montecarlo", "--flights", "1", "--profile-sigma", "1"),
        ("montecarlo", "--flights", "3", "--chunk-flights", "2", "--profile-sigma", "1"),
        (
            "tune",
            "--flights",
            "1",
            "--profile-sigma",
            "1",
            "--map-points",
            "2",
            "2",
            "--candidates",
            "6",
        ),
    ],
    ids=["montecarlo: 1 flight", "montecarlo: a last chunk of 1", "tune: 1 flight"],
)
def test_a_chunk_of_one_flight_under_a_profile_is_flown(capsys, argv):
    data = run_json(capsys, *argv, "--period", "0.1", "--workers", "1")
    assert data["flights"] == int(argv[2])
