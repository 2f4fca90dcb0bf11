"""The correction loop's parameters on the command line: --gain,
--time-constant and --alpha-limit reach every command that flies the loop, are
reported back, and bad values are one line."""

from __future__ import annotations

import pytest

from device.emulator import start_emulator

from .test_cli import run_json, run_or_exit

LOOP = ["--gain", "3e-4", "--time-constant", "0.3", "--alpha-limit", "0.05"]
FLOWN = {"gain_rad_per_m": 3e-4, "time_constant_s": 0.3, "alpha_limit_rad": 0.05}


def test_simulate_flies_the_loop_it_is_given(capsys):
    base = ["simulate", "--correction", "--wind", "22", "--reference-wind", "10"]
    default = run_json(capsys, *base)
    tuned = run_json(capsys, *base, *LOOP)
    assert tuned["loop"] == FLOWN and default["loop"]["gain_rad_per_m"] == 1e-4
    assert abs(tuned["range_m"] - default["range_m"]) > 10.0
    # only k: T and the limit stay the defaults
    k_only = run_json(capsys, *base, "--gain", "3e-4")
    assert k_only["loop"] == {**default["loop"], "gain_rad_per_m": 3e-4}


def test_table2_and_montecarlo_fly_it(capsys):
    default = run_json(capsys, "table2")
    tuned = run_json(capsys, "table2", *LOOP)
    assert tuned["loop"] == FLOWN
    assert tuned["rows"][0]["corrected_m"] != default["rows"][0]["corrected_m"]
    assert tuned["rows"][0]["uncorrected_m"] == default["rows"][0]["uncorrected_m"]
    mc = ["montecarlo", "--flights", "100", "--workers", "1", "--seed", "2"]
    plain, other = run_json(capsys, *mc), run_json(capsys, *mc, *LOOP)
    assert other["loop"] == FLOWN
    assert other["corrected"]["p95_abs_m"] != plain["corrected"]["p95_abs_m"]
    assert other["uncorrected"] == plain["uncorrected"]  # the same seeded cases


@pytest.mark.slow
def test_hil_flies_it():
    import json
    import subprocess
    import sys

    with start_emulator("host", "tcp") as emu:
        out = subprocess.run(
            [
                sys.executable,
                "-m",
                "app.cli",
                "hil",
                "--port",
                emu.url,
                "--wind",
                "16",
                *LOOP,
                "--json",
            ],
            capture_output=True,
            text=True,
            timeout=120,
            check=True,
        ).stdout
    data = json.loads(out)
    assert data["loop"] == FLOWN
    assert abs(data["range_m"] - data["simulation_range_m"]) < 10.0  # the same loop both


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["simulate", "--gain", "-1"], "argument --gain: must be in [0, 1] rad/m (got -1)"),
        (["table2", "--time-constant", "0"], "argument --time-constant: must be in [0.01, 10] s"),
        (["montecarlo", "--alpha-limit", "0"], "argument --alpha-limit: must be in (0, 0.35] rad"),
        (["simulate", "--gain", "fast"], "argument --gain: 'fast' is not a number"),
    ],
)
def test_bad_loop_values_are_one_line(capsys, argv, message):
    code, out, err = run_or_exit(capsys, *argv)
    assert code == 2 and out == "" and message in err, err


def test_a_vehicle_files_loop_is_flown_and_an_option_overrides_it(capsys, tmp_path):
    from app.cli import main

    assert main(["vehicle"]) == 0
    plain = capsys.readouterr().out
    assert "[loop]" not in plain  # (a file without one: the server takes it)
    toml = plain + "\n[loop]\ngain_rad_per_m = 0.0001\nalpha_limit_rad = 0.0873\n"
    path = tmp_path / "tuned.toml"
    path.write_text(toml.replace("gain_rad_per_m = 0.0001", "gain_rad_per_m = 0.0003"))
    flown = run_json(capsys, "simulate", "--vehicle", str(path), "--correction")
    assert flown["loop"]["gain_rad_per_m"] == 3e-4
    override = run_json(capsys, "simulate", "--vehicle", str(path), "--gain", "2e-4")
    assert override["loop"]["gain_rad_per_m"] == 2e-4
    assert main(["vehicle", "--vehicle", str(path)]) == 0  # written back as read
    assert "gain_rad_per_m = 0.0003" in capsys.readouterr().out
    # a bad [loop] is one line naming the file and the field
    path.write_text(toml.replace("alpha_limit_rad = 0.0873", "alpha_limit_rad = 0.5"))
    code, _, err = run_or_exit(capsys, "simulate", "--vehicle", str(path))
    assert code == 2 and f"{path}: loop.alpha_limit_rad: must be in (0, 0.35] rad (got" in err


def test_model_error_flies_the_loop_it_is_given(capsys):
    data = run_json(capsys, "model-error", "--gain", "3e-4")
    assert data["loop"]["gain_rad_per_m"] == 3e-4
