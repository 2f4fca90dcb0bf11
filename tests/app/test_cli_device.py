"""`ocsbench device …` against the firmware started by `ocsbench device emulate`."""

from __future__ import annotations

import json
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from app.cli import main
from app.resources import EXAMPLES_DIR
from device.client import DeviceClient
from device.params import crc_of, parameters_for
from device.spec import PARAMETERS, PROTOCOL_VERSION
from sim import FlightConfig, solve_pitch

from ..device.forge import with_crc32


@pytest.fixture(scope="module", params=["tcp", "pty"])
def emulate(request):
    exe = shutil.which("ocsbench", path=str(Path(sys.executable).parent))
    proc = subprocess.Popen(
        [exe, "device", "emulate", "--transport", request.param],
        stdout=subprocess.PIPE,
        text=True,
    )
    url = proc.stdout.readline().strip()
    firmware = subprocess.run(["pgrep", "-P", str(proc.pid)], capture_output=True, text=True)
    children = [int(p) for p in firmware.stdout.split()]
    assert children, "emulate started the firmware"
    yield url
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=10) == 0
    time.sleep(0.2)
    for pid in children:  # the firmware the command started is gone with it
        stat = Path(f"/proc/{pid}/stat")
        assert not stat.exists() or stat.read_text().split()[2] == "Z"  # gone, or a zombie


def run_json(capsys, *argv):
    code = main([*argv, "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    return json.loads(out)


def test_emulate_prints_the_url_first(emulate):
    assert emulate.startswith(("socket://127.0.0.1:", "/dev/pts/"))


def test_info(capsys, emulate):
    info = run_json(capsys, "device", "info", "--port", emulate)
    assert info["protocol_version"] == PROTOCOL_VERSION
    assert info["board"] in ("host-tcp", "host-pty")
    assert info["state"] == "idle" and info["streams_dropped"] == 0 and info["sessions"] >= 0
    assert info["storage"] == "none" and info["boots"] == 0  # the emulator here keeps nothing


def test_push_solves_the_pitch_and_commits(capsys, emulate):
    data = run_json(capsys, "device", "push", "--port", emulate, "--range", "11000", "--wind", "10")
    assert data["committed"] is True and "verified" not in data
    pitch = solve_pitch(11_000.0, 10.0).pitch_rad
    expected = parameters_for(FlightConfig(pitch_rad=pitch, wind_mps=10.0), target_range_m=11e3)
    assert data["active_crc32"] == f"0x{crc_of(expected):08X}"
    assert {r["name"]: r["read"] for r in data["readback"]} == expected


def test_push_with_an_explicit_pitch(capsys, emulate):
    data = run_json(
        capsys,
        "device",
        "push",
        "--port",
        emulate,
        "--range",
        "9000",
        "--wind",
        "4",
        "--pitch",
        "0.6",
    )
    assert data["committed"] is True
    assert data["readback"][0] == {"name": "pitch_rad", "sent": 0.6, "read": 0.6, "exact": True}


EXAMPLE = str(EXAMPLES_DIR / "rocket-with-curves.toml")


def test_a_rocket_with_curves_is_pushed_with_its_tables_and_verified(capsys, emulate):
    launch = [
        "--port",
        emulate,
        "--range",
        "11000",
        "--wind",
        "10",
        "--vehicle",
        EXAMPLE,
        "--charge-temperature-c",
        "35",
    ]
    pushed = run_json(capsys, "device", "push", *launch)
    assert pushed["committed"] is True
    thrust, drag = pushed["tables"]["thrust_curve"], pushed["tables"]["drag_curve"]
    assert (thrust["points"], drag["points"]) == (10, 11) and thrust["exact"] and drag["exact"]
    assert thrust["thrust_time_s"][-1] == pytest.approx(1.75 / 1.06)  # s = 1 + 0.003 * 20
    assert drag["drag_mach"] == [0.0, 0.6, 0.8, 0.9, 1.0, 1.1, 1.2, 1.5, 2.0, 2.5, 3.0]
    data = run_json(capsys, "device", "verify", *launch)
    assert data["ok"] is True and data["max_deviation_m"] <= 0.1
    assert data["streamed_crc32"] == pushed["active_crc32"]
    # Another charge temperature is another set: verify says so and writes nothing.
    code = main(["device", "verify", *launch[:-1], "15"])
    _, err = capsys.readouterr()
    assert code == 2 and "not this configuration" in err
    # The text output: one line a table, its points on request.
    assert main(["device", "push", *launch, "--tables"]) == 0
    out = capsys.readouterr().out
    assert "thrust_curve          10 points, CRC32 0x" in out and "drag_curve" in out
    assert "thrust_time_s[0]" not in out and "1.650943396" in out  # 1.75 / 1.06


FORECAST = str(EXAMPLES_DIR / "wind-forecast.csv")


def test_a_hot_high_site_and_a_forecast_are_pushed_and_verified(capsys, emulate):
    launch = [
        "--port",
        emulate,
        "--range",
        "11000",
        "--reference-wind-profile",
        FORECAST,
        "--site-altitude-m",
        "2500",
        "--ground-temperature-c",
        "35",
        "--ground-pressure-hpa",
        "765",
    ]
    pushed = run_json(capsys, "device", "push", *launch)
    assert pushed["committed"] is True
    wind = pushed["tables"]["reference_wind_profile"]
    assert wind["points"] == 6 and wind["exact"] and wind["wind_mps"][2] == 11.0
    data = run_json(capsys, "device", "verify", *launch)
    assert data["ok"] is True and data["max_deviation_m"] <= 0.1
    # Another site is another set: verify says so and writes nothing.
    code = main(["device", "verify", *launch[:-1], "760"])
    _, err = capsys.readouterr()
    assert code == 2 and "not this configuration" in err


def test_verify_without_options_is_the_self_test(capsys, emulate):
    data = run_json(capsys, "device", "verify", "--port", emulate)
    assert data["ok"] is True
    assert data["max_deviation_m"] <= 0.1
    assert data["samples"] > 5_000
    calibration = parameters_for(FlightConfig())
    assert data["streamed_crc32"] == f"0x{crc_of(calibration):08X}"  # it pushed it


def test_verify_with_push_options_checks_the_held_set_without_writing(capsys, emulate):
    launch = ["--port", emulate, "--range", "10500", "--wind", "8"]
    pushed = run_json(capsys, "device", "push", *launch)
    data = run_json(capsys, "device", "verify", *launch)
    assert data["ok"] is True and data["max_deviation_m"] <= 0.1
    assert data["active_crc32"] == data["streamed_crc32"] == pushed["active_crc32"]
    code = main(["device", "verify", "--port", emulate, "--range", "10000", "--wind", "8"])
    _, err = capsys.readouterr()
    assert code == 2 and "not this configuration" in err and "nothing was written" in err
    info = run_json(capsys, "device", "info", "--port", emulate)
    assert info["active_crc32"] == pushed["active_crc32"]  # untouched


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["device", "info", "--port", "socket://127.0.0.1:1"], "--port: cannot open"),
        (["device", "info", "--port", "/dev/no-such-tty"], "--port: cannot open"),
        (["device", "emulate", "--target", "due"], "invalid choice: 'due'"),
    ],
)
def test_device_errors_are_one_line(capsys, argv, message):
    try:
        code = main(argv)
    except SystemExit as exc:
        code = exc.code
    _, err = capsys.readouterr()
    assert code == 2
    assert message in err and err.count("\n") == 1


def test_push_of_an_unreachable_range_is_refused_before_the_device(capsys, emulate):
    code = main(["device", "push", "--port", emulate, "--range", "40000", "--wind", "10"])
    _, err = capsys.readouterr()
    assert code == 2
    assert "beyond reach" in err


def _emulate(*argv):
    exe = shutil.which("ocsbench", path=str(Path(sys.executable).parent))
    proc = subprocess.Popen([exe, "device", "emulate", *argv], stdout=subprocess.PIPE, text=True)
    return proc, proc.stdout.readline().strip()


@pytest.mark.slow
def test_pair_over_usb_then_push_over_wifi_only_with_the_key(capsys, tmp_path, monkeypatch):
    """The board owner's flow: a new key and the access point set over the USB port,
    then on the network link a push without the key is refused and one with it lands."""
    nvs, key = tmp_path / "nvs.bin", tmp_path / "unit.key"
    password = tmp_path / "wifi.txt"
    password.write_text("correct horse battery\n")
    password.chmod(0o600)
    usb, url = _emulate("--transport", "pty", "--pairing", str(nvs))
    try:
        pair = ["device", "pair", "--port", url, "--key-file", str(key), "--new-key"]
        trace = tmp_path / "pair.trace"
        out = run_json(
            capsys,
            *pair,
            "--ssid",
            "OCS field",
            "--password-file",
            str(password),
            "--trace",
            str(trace),
        )
        dump = trace.read_text()
        assert " > PAIR #" in dump and " > WIFI #" in dump and "[redacted]" in dump
        assert key.read_text().strip() not in dump and "correct horse" not in dump
        assert key.read_text().strip()[:16] not in dump.replace(" ", "")  # nor its bytes
        assert trace.stat().st_mode & 0o777 == 0o600
        assert out["paired"] and out["wifi_set"] and len(out["key_id"]) == 8
        assert key.stat().st_mode & 0o777 == 0o600
        code = main(["device", "pair", "--port", url, "--key-file", str(key), "--new-key"])
        assert code == 2 and "exists already" in capsys.readouterr().err
    finally:
        usb.terminate(), usb.wait(timeout=10)
    wifi, url = _emulate("--transport", "tcp", "--pairing", str(nvs))
    try:
        monkeypatch.delenv("OCS_DEVICE_KEY_FILE", raising=False)
        push = ["device", "push", "--port", url, "--range", "11000", "--wind", "10"]
        code = main(push)
        err = capsys.readouterr().err
        assert code == 1 and "not signed with its key" in err and err.count("\n") == 1
        info = run_json(capsys, "device", "info", "--port", url)
        assert info["paired"] and not info["configured"] and info["auth_refused"] == 1
        assert info["key_id"] == out["key_id"]
        code = main(["device", "pair", "--port", url, "--key-file", str(key)])
        assert code == 1 and "USB serial port only" in capsys.readouterr().err
        other = tmp_path / "other.key"  # another key: the same, real reason
        code = main(["device", "pair", "--port", url, "--key-file", str(other), "--new-key"])
        assert code == 1 and "USB serial port only" in capsys.readouterr().err
        monkeypatch.setenv("OCS_DEVICE_KEY_FILE", str(key))  # as the server takes it
        assert run_json(capsys, *push)["committed"]
        key.chmod(0o644)
        code = main(push)
        assert code == 2 and "OCS_DEVICE_KEY_FILE" in capsys.readouterr().err
    finally:
        wifi.terminate(), wifi.wait(timeout=10)


def test_verify_says_the_unit_does_not_hold_a_set_forged_under_its_crc32(capsys, emulate):
    launch = ["--port", emulate, "--range", "11000", "--wind", "10"]
    assert run_json(capsys, "device", "push", *launch)["committed"]
    with DeviceClient(emulate) as other:  # another rocket under the pushed CRC32
        held = {p.name: other.get(p.name) for p in PARAMETERS}
        other.push(with_crc32({**held, "mass_kg": 40.0, "launch_speed_mps": 15.0}, crc_of(held)))
    with pytest.raises(SystemExit) as failed:
        main(["device", "verify", *launch])
    out = capsys.readouterr().out
    assert failed.value.code == 1
    assert out.startswith(
        "the unit does NOT hold this configuration (its CRC32 matches, not its flight)"
    ) and out.rstrip().endswith("FAILED")
