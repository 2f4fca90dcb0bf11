"""`ocsbench tune`: its JSON, `montecarlo` re-finding its objective with the
same seed, the vehicle file it writes, its plot, Ctrl-C, and bad input in one line."""

from __future__ import annotations

import contextlib
import io
import json
import os
import pty
import re
import select
import signal
import subprocess
import sys
import time

import pytest

from app.cli import main
from app.vehicle_file import read_vehicle_file

from .test_cli import run, run_json

# Small and on one process: a candidate is ~0.4 s here.
SMALL = [
    "--flights",
    "200",
    "--seed",
    "3",
    "--map-points",
    "3",
    "2",
    "--candidates",
    "9",
    "--workers",
    "1",
]


@pytest.fixture(scope="module")
def tuned():
    out = io.StringIO()  # (module scope, once for the tests below: capsys is per test)
    with contextlib.redirect_stdout(out):
        assert main(["tune", *SMALL, "--json"]) == 0
    return json.loads(out.getvalue())


@pytest.mark.slow
def test_the_json_reports_the_search_and_the_tuned_loop(tuned):
    assert tuned["objective"] == "p95_abs" and tuned["flights"] == 200
    assert tuned["objective_m"] <= tuned["baseline_objective_m"] < tuned["uncorrected_objective_m"]
    assert tuned["baseline"]["gain_rad_per_m"] == 1e-4  # it starts from the loop given
    assert tuned["tuned_loop"] == {
        "gain_rad_per_m": tuned["best"]["gain_rad_per_m"],
        "time_constant_s": tuned["best"]["time_constant_s"],
        "alpha_limit_rad": 0.0873,
    }
    assert len(tuned["candidates"]) <= 9
    assert len(tuned["map_objective_m"]) == 3 and len(tuned["map_objective_m"][0]) == 2
    assert 0.0 <= tuned["best"]["saturated_share"] <= 1.0
    sweep = tuned["table2"]
    assert [r["wind_deviation_mps"] for r in sweep] == [-12, -9, -6, -3, 0, 3, 6, 9, 12]
    assert sweep[0]["tuned_corrected_m"] != sweep[0]["baseline_corrected_m"]
    assert tuned["dispersion"]["seed"] == 3 and tuned["loop"]["gain_rad_per_m"] == 1e-4


@pytest.mark.slow
def test_montecarlo_with_the_tuned_gains_and_seed_finds_its_objective(capsys, tuned):
    loop = tuned["tuned_loop"]
    check = run_json(
        capsys,
        "montecarlo",
        "--flights",
        "200",
        "--seed",
        "3",
        "--workers",
        "1",
        "--gain",
        repr(loop["gain_rad_per_m"]),
        "--time-constant",
        repr(loop["time_constant_s"]),
    )
    assert check["corrected"]["p95_abs_m"] == tuned["objective_m"]
    assert check["uncorrected"]["p95_abs_m"] == tuned["uncorrected_objective_m"]


@pytest.mark.slow
def test_chunks_other_than_montecarlos_are_re_checked_with_the_same_chunks(capsys):
    argv = ["--flights", "200", "--seed", "3", "--workers", "1", "--chunk-flights", "80"]
    data = run_json(capsys, "tune", *argv, "--map-points", "2", "2", "--candidates", "6")
    loop = data["tuned_loop"]
    gains = [
        "--gain",
        repr(loop["gain_rad_per_m"]),
        "--time-constant",
        repr(loop["time_constant_s"]),
    ]
    same = run_json(capsys, "montecarlo", *argv, *gains)
    assert same["dispersion"]["chunk_flights"] == 80
    assert same["corrected"]["p95_abs_m"] == data["objective_m"]
    other = run_json(capsys, "montecarlo", *argv[:-2], *gains)  # 2,500 a chunk: other draws
    assert other["corrected"]["p95_abs_m"] != data["objective_m"]


@pytest.mark.slow
def test_it_writes_the_tuned_loop_into_the_vehicle_file(capsys, tmp_path):
    _, out, _ = run(capsys, "vehicle")
    mine = tmp_path / "mine.toml"
    mine.write_text(out.replace("mass_kg = 66.0", "mass_kg = 70.0"))
    written = tmp_path / "tuned.toml"
    data = run_json(
        capsys,
        "tune",
        *SMALL,
        "--candidates",
        "7",
        "--vehicle",
        str(mine),
        "--write",
        str(written),
        "--objective",
        "sigma",
    )
    file = read_vehicle_file(written)
    assert file.has_loop and file.loop.model_dump() == data["tuned_loop"]
    text = written.read_text()  # what it was tuned for, above the [loop]
    assert "# Tuned by `ocsbench tune`" in text and "seed 3" in text and "tune again" in text
    (tmp_path / "a-dir.toml").mkdir()
    code, _, err = run(capsys, "tune", *SMALL, "--write", str(tmp_path / "a-dir.toml"))
    assert code == 2 and "is a directory" in err  # refused before any flight
    assert file.vehicle.mass_kg == 70.0  # the rest is the vehicle tuned for
    # the file's loop is the one flown: montecarlo with it re-finds the objective
    check = run_json(
        capsys,
        "montecarlo",
        "--flights",
        "200",
        "--seed",
        "3",
        "--workers",
        "1",
        "--vehicle",
        str(written),
    )
    assert check["loop"] == data["tuned_loop"]
    assert check["corrected"]["sigma_m"] == data["objective_m"]


@pytest.mark.slow
def test_the_text_the_plot_and_a_pool(capsys, tmp_path):
    plot = tmp_path / "map.png"
    code, out, err = run(
        capsys,
        "tune",
        *SMALL[:-2],
        "--candidates",
        "7",
        "--workers",
        "2",
        "--plot",
        str(plot),
        "--wind-model",
        "relative",
    )
    assert code == 0, err
    assert "starting loop" in out and "tuned" in out and "re-check: ocsbench montecarlo" in out
    assert "--json (and this command's other options): corrected.p95_abs_m is" in out
    assert "wind model relative" in out and "Table 2 sweep" in out
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--gain-range", "1e-2", "1e-6"], "--gain-range: LOW must be below HIGH"),
        (["--gain-range", "0", "1e-2"], "argument --gain-range: must be in (0, 1] rad/m"),
        (["--time-constant-range", "2", "2"], "--time-constant-range: LOW must be below HIGH"),
        (["--candidates", "6"], "--candidates: must be at least 7 (the starting loop and the 3"),
        (["--map-points", "1", "2"], "argument --map-points: must be in [2, 25]"),
        (["--objective", "mean"], "argument --objective: invalid choice"),
        (["--write", "tuned.txt"], "--write: the file must end in .toml"),
        (["--write", "/no/such/dir/x.toml"], "--write: no such directory"),
        (["--write", "/tmp"], "--write: the file must end in .toml"),
        (["--plot", "map.jpg"], "--plot: the file must end in .png"),
        (["--gain", "2"], "argument --gain: must be in [0, 1] rad/m"),
    ],
)
def test_bad_input_is_one_line(capsys, extra, message):
    try:
        code = main(["tune", *SMALL, *extra])
    except SystemExit as exc:  # (argparse's own refusals)
        code = exc.code
    out, err = capsys.readouterr()
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and message in err and "Traceback" not in err, err


def _read_until(fd: int, pattern: re.Pattern[str], seen: list[str], limit_s: float) -> bool:
    """Read the terminal `fd` into `seen` until `pattern` matches what was read (True)
    or the command ends or `limit_s` passes (False): a state, not a time, to wait for."""
    deadline = time.monotonic() + limit_s
    while not pattern.search("".join(seen)):
        ready, _, _ = select.select([fd], [], [], max(0.0, deadline - time.monotonic()))
        if not ready:
            return False
        try:
            chunk = os.read(fd, 4096)
        except OSError:  # (EIO: the command ended and closed the terminal)
            return False
        if not chunk:
            return False
        seen.append(chunk.decode(errors="replace"))
    return True


@pytest.mark.parametrize(
    "phase",
    [
        pytest.param(re.compile(r" 1/60 candidates"), id="map"),
        # The map is the starting loop and 9 x 4 points (37 candidates, flown together);
        # the 38th is the search's first, and the search flies one loop at a time.
        pytest.param(re.compile(r" 38/60 candidates"), id="search"),
    ],
)
@pytest.mark.slow
def test_ctrl_c_cancels_in_one_line_and_writes_nothing(tmp_path, phase):
    # In the map (both workers busy), in the search (one worker idle: it must not
    # print a traceback of its own). Its stderr is a terminal, as a user's is: the
    # progress bar says where it is, and the test presses Ctrl-C there.
    written = tmp_path / "never.toml"
    terminal, their_end = pty.openpty()
    process = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "app.cli",
            "tune",
            "--flights",
            "500",
            "--workers",
            "2",
            "--write",
            str(written),
        ],
        stdout=subprocess.PIPE,
        stderr=their_end,
        text=True,
        start_new_session=True,  # its own group: Ctrl-C reaches the pool's workers too
        # Ctrl-C as a terminal delivers it: a runner started in the background by a
        # shell without job control (CI scripts) ignores SIGINT, and a child inherits that.
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    os.close(their_end)
    seen: list[str] = []
    try:
        assert _read_until(terminal, phase, seen, limit_s=120), "".join(seen)
        os.killpg(process.pid, signal.SIGINT)
        out, _ = process.communicate(timeout=60)
        _read_until(terminal, re.compile(r"cancelled\r?\n"), seen, limit_s=10)
    finally:
        os.close(terminal)
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()
    err = "".join(seen).replace("\r\n", "\n")
    assert process.returncode == 2, err
    # The bar's line ended, then the one line; nothing else (no worker's traceback).
    assert err.endswith(" candidates\nocsbench tune: error: cancelled\n"), repr(err[-200:])
    assert "Traceback" not in err and out == ""
    assert not written.exists()
