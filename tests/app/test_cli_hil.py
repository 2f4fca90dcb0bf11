import json

import pytest

from app.cli import main
from device.emulator import start_emulator
from tests.reference_samples import rm_samples


@pytest.fixture(scope="module")
def device_url():
    with start_emulator("host", "tcp") as emu:
        yield emu.url


@pytest.mark.slow
def test_hil_sweep_json_has_the_table2_rows_and_timing(capsys, device_url):
    assert main(["hil", "--port", device_url, "--sweep", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert [r["wind_deviation_mps"] for r in data["rows"]] == [-12, -9, -6, -3, 0, 3, 6, 9, 12]
    assert set(data["rows"][0]) == {"wind_deviation_mps", "uncorrected_m", "corrected_m"}
    assert data["timing"]["samples"] == rm_samples()


def test_hil_single_flight_reports_the_simulation_beside_it(capsys, device_url):
    assert main(["hil", "--port", device_url, "--wind", "16", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert abs(data["range_m"] - data["simulation_range_m"]) < 10.0


def test_hil_bad_input_is_one_line(capsys, device_url):
    assert main(["hil", "--port", "socket://127.0.0.1:1"]) == 2
    assert "--port: cannot open" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exit_:
        main(["hil", "--port", device_url, "--wind", "45"])
    err = capsys.readouterr().err
    assert exit_.value.code == 2
    assert "--wind: must be in [-30, 30] m/s (got 45)" in err and err.count("\n") == 1
