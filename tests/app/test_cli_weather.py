"""The weather on the command line: the site's air and the wind profiles
on every command that flies, their one-line errors, and the profile file's rules."""

from __future__ import annotations

import pytest

from app.curve_files import CurveFileError, parse_wind_csv
from app.resources import EXAMPLES_DIR as EXAMPLES

from .test_cli import run_json
from .test_cli import run_or_exit as run

FORECAST = str(EXAMPLES / "wind-forecast.csv")
HOT_HIGH = [
    "--site-altitude-m",
    "2500",
    "--ground-temperature-c",
    "35",
    "--ground-pressure-hpa",
    "765",
]


def test_simulate_flies_the_site_and_says_which_air(capsys):
    standard = run_json(capsys, "simulate")
    hot = run_json(capsys, "simulate", *HOT_HIGH)
    assert (
        standard["site_altitude_m"],
        standard["ground_temperature_c"],
        standard["ground_pressure_hpa"],
    ) == (0.0, 15.0, 1013.25)
    assert (hot["site_altitude_m"], hot["ground_temperature_c"], hot["ground_pressure_hpa"]) == (
        2500.0,
        35.0,
        765.0,
    )
    assert hot["range_m"] - standard["range_m"] > 500.0
    # only the altitude: the standard atmosphere's temperature and pressure there
    high = run_json(capsys, "simulate", "--site-altitude-m", "2500")
    assert high["ground_temperature_c"] == pytest.approx(-1.25)
    assert high["ground_pressure_hpa"] == pytest.approx(746.9, abs=0.1)


def test_a_constant_profile_file_is_the_constant_wind(capsys, tmp_path):
    path = tmp_path / "flat.csv"
    path.write_text("altitude_m,wind_mps\n0,16\n5000,16\n")
    flat = run_json(
        capsys, "simulate", "--wind-profile", str(path), "--reference-wind", "10", "--correction"
    )
    wind = run_json(capsys, "simulate", "--wind", "16", "--reference-wind", "10", "--correction")
    assert flat["range_m"] == wind["range_m"]
    assert flat["wind_mps"] is None and flat["wind_profile"] == [[0.0, 5000.0], [16.0, 16.0]]


def test_the_profiles_reach_the_rocket_and_the_reference_model(capsys):
    both = run_json(
        capsys,
        "simulate",
        "--wind-profile",
        FORECAST,
        "--reference-wind-profile",
        FORECAST,
        "--correction",
    )
    assert both["range_m"] == pytest.approx(both["reference_range_m"], abs=0.5)
    assert both["reference_wind_profile"][1] == [6.0, 8.0, 11.0, 13.0, 14.0, 12.0]
    constant = run_json(capsys, "simulate", "--wind", "6", "--correction")
    assert abs(both["range_m"] - constant["range_m"]) > 50.0


@pytest.mark.slow
def test_pitch_table2_and_montecarlo_take_the_forecast(capsys):
    pitch = run_json(
        capsys, "pitch", "--range", "11000", "--reference-wind-profile", FORECAST, *HOT_HIGH
    )
    assert pitch["wind_mps"] is None
    again = run_json(
        capsys,
        "simulate",
        "--pitch",
        str(pitch["pitch_rad"]),
        "--wind-profile",
        FORECAST,
        *HOT_HIGH,
    )
    assert again["range_m"] == pytest.approx(11_000.0, abs=1.0)
    rows = run_json(capsys, "table2", "--reference-wind-profile", FORECAST)["rows"]
    zero = next(r for r in rows if r["wind_deviation_mps"] == 0.0)
    assert zero["uncorrected_m"] == pytest.approx(zero["corrected_m"], abs=1.0)
    calm = run_json(
        capsys,
        "montecarlo",
        "--flights",
        "200",
        "--workers",
        "1",
        "--reference-wind-profile",
        FORECAST,
        "--wind-sigma",
        "0",
    )
    varying = run_json(
        capsys,
        "montecarlo",
        "--flights",
        "200",
        "--workers",
        "1",
        "--reference-wind-profile",
        FORECAST,
        "--wind-sigma",
        "0",
        "--profile-sigma",
        "3",
        "--profile-correlation",
        "800",
    )
    assert calm["uncorrected"]["std_m"] == 0.0
    assert varying["uncorrected"]["std_m"] > 10.0
    assert varying["dispersion"]["profile_sigma_mps"] == 3.0


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (
            ["simulate", "--wind", "12", "--wind-profile", FORECAST],
            "--wind: give --wind or --wind-profile, not both",
        ),
        (
            ["simulate", "--wind-profile", "/nonexistent.csv"],
            "--wind-profile: no such file: /nonexistent.csv",
        ),
        (
            ["simulate", "--site-altitude-m", "3000", "--ground-pressure-hpa", "1013.25"],
            "--ground-pressure-hpa: 1013.25 hPa is not a pressure at 3000 m",
        ),
        (
            ["simulate", "--site-altitude-m", "6000"],
            "argument --site-altitude-m: must be in [-500, 5000] m (got 6000)",
        ),
        (
            ["simulate", "--ground-temperature-c", "75"],
            "argument --ground-temperature-c: must be in [-60, 60]",
        ),
        (["pitch", "--range", "11000"], "--wind: the reference wind is needed"),
        (["table2", "--wind-profile", FORECAST], "unrecognized arguments: --wind-profile"),
    ],
)
def test_bad_weather_is_one_line(capsys, argv, message):
    code, out, err = run(capsys, *argv)
    assert code != 0 and out == ""
    assert message in err and len(err.strip().splitlines()) == 1, err


def test_a_bad_profile_file_names_the_file_and_the_line(capsys, tmp_path):
    path = tmp_path / "bad.csv"
    path.write_text("altitude_m,wind_mps\n0,5\n1000,40\n")
    code, _, err = run(capsys, "simulate", "--wind-profile", str(path))
    assert code != 0
    assert f"--wind-profile: {path}: line 3: wind 40 m/s: allowed [-30, 30] m/s" in err


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("0,5\n100,6\n", "w.csv: line 1: the header must be altitude_m,wind_mps, got '0,5'"),
        ("wind_mps,altitude_m\n5,0\n", "w.csv: line 1: the header must be altitude_m,wind_mps"),
        ("altitude_m,wind_mps\n", "w.csv: the profile is empty"),
        ("", "w.csv: empty"),
        ("altitude_m,wind_mps\n0,5\n0,6\n", "w.csv: line 3: altitude 0 m is not above 0 m"),
        ("altitude_m,wind_mps\n0,5\n-10,6\n", "w.csv: line 3: altitude -10 m: allowed [0, 30"),
        ("altitude_m,wind_mps\n0,5,7\n", "w.csv: line 2: expected altitude_m,wind_mps, got"),
        ("altitude_m,wind_mps\n0,five\n", "w.csv: line 2: expected altitude_m,wind_mps"),
        (
            "altitude_m,wind_mps\n" + "".join(f"{i * 10},1\n" for i in range(61)),
            "w.csv: 61 rows, more than the 60 a unit holds",
        ),
    ],
)
def test_a_bad_profile_is_one_line_naming_the_file_and_the_line(text, message):
    with pytest.raises(CurveFileError) as info:
        parse_wind_csv(text, "w.csv")
    assert message in str(info.value) and "\n" not in str(info.value)


def test_a_profile_with_comments_and_a_header_in_capitals():
    text = "# forecast 12Z\nAltitude_m, Wind_mps\n0, 4 # ground\n\n800,9\n"
    profile = parse_wind_csv(text, "w.csv")
    assert profile.altitudes_m == (0.0, 800.0) and profile.winds_mps == (4.0, 9.0)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (
            ["montecarlo", "--reference-wind", "12", "--reference-wind-profile", FORECAST],
            "--reference-wind: give --reference-wind or --reference-wind-profile, not both",
        ),
        (
            [
                "device",
                "push",
                "--port",
                "socket://127.0.0.1:9",
                "--range",
                "11000",
                "--wind",
                "10",
                "--reference-wind-profile",
                FORECAST,
            ],
            "--wind: give --wind or --reference-wind-profile, not both",
        ),
        (
            ["device", "push", "--port", "socket://127.0.0.1:9", "--range", "11000"],
            "--wind: required (the reference wind, m/s), or a wind profile",
        ),
        (
            [
                "hil",
                "--port",
                "socket://127.0.0.1:9",
                "--sweep",
                "--reference-wind-profile",
                FORECAST,
            ],
            "--reference-wind-profile: not with --sweep",
        ),
    ],
)
def test_a_constant_and_a_profile_are_never_both_taken(capsys, argv, message):
    code, _, err = run(capsys, *argv)
    assert code == 2 and message in err, err


def test_table2_says_which_reference_and_air_it_flew(capsys):
    code, out, _ = run(
        capsys, "table2", "--reference-wind-profile", FORECAST, "--site-altitude-m", "500"
    )
    assert code == 0
    assert "the reference wind profile (6 rows, ΔVw added at every level)" in out
    assert "site 500 m" in out and "not the model's error" in out
    data = run_json(capsys, "table2", "--reference-wind-profile", FORECAST)
    assert data["reference_wind_mps"] is None and data["reference_wind_profile"][0][-1] == 4500
