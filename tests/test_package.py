"""The package as `pip install` / `pipx install` leaves it: a wheel built from the tree,
installed into a fresh virtual environment in a folder outside the repository, run
from another folder. The dashboard, the manual, the API, the emulator (built into the
user's cache) and a push and verify work; nothing is written into the package or the
working folder; the database is in the user's data folder."""

from __future__ import annotations

import json
import os
import select
import shutil
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

from tests.live_server import free_port

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[1]
LOCK = ROOT / "requirements" / "lock.txt"
UV = shutil.which("uv", path=str(Path(sys.executable).parent))


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """(the venv's bin folder, the environment its commands run in, a working folder)."""
    base = tmp_path_factory.mktemp("installed")
    assert ROOT not in base.parents
    wheels = base / "wheels"
    # An sdist first, then the wheel from it (in uv's own folder: nothing is built in the
    # clone, where a build/ left by setuptools would slip stale files into a wheel), its
    # build backend and MkDocs at the lock's versions.
    built = subprocess.run(
        [UV, "build", "--out-dir", str(wheels), "--build-constraint", str(LOCK), str(ROOT)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert built.returncode == 0, built.stderr[-3000:]
    (wheel,) = wheels.glob("ocs_bench-*.whl")
    venv = base / "venv"
    subprocess.run(
        [UV, "venv", "-q", "--python", sys.executable, str(venv)], check=True, timeout=120
    )
    # The versions the clone runs (its lock), so the test is of the package, not of
    # whatever PyPI has today.
    done = subprocess.run(
        [
            UV,
            "pip",
            "install",
            "-q",
            "--python",
            str(venv / "bin" / "python"),
            str(wheel),
            "--constraint",
            str(LOCK),
        ],
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    work = base / "work"
    work.mkdir()
    env = {
        "PATH": f"{venv / 'bin'}:/usr/bin:/bin",
        "HOME": str(base / "home"),
        "XDG_DATA_HOME": str(base / "data"),
        "XDG_CACHE_HOME": str(base / "cache"),
        "LANG": "C.UTF-8",
    }
    return venv / "bin", env, work


def run(installed, *args: str, timeout: float = 120) -> subprocess.CompletedProcess:
    bin_dir, env, work = installed
    return subprocess.run(
        [str(bin_dir / "ocsbench"), *args],
        capture_output=True,
        text=True,
        env=env,
        cwd=work,
        timeout=timeout,
    )


def site_packages(installed) -> Path:
    bin_dir, _, _ = installed
    (found,) = (bin_dir.parent / "lib").glob("python3*/site-packages")
    return found


def test_the_installed_tool_simulates_from_any_folder(installed):
    done = run(installed, "simulate", "--pitch", "0.52", "--wind", "8", "--json")
    assert done.returncode == 0, done.stderr
    assert 10_000 < json.loads(done.stdout)["range_m"] < 12_000
    assert "from sim" not in done.stderr


def test_the_installed_emulator_builds_in_the_users_cache_and_takes_a_push(installed):
    bin_dir, env, work = installed
    errors = work.parent / "emulate.err"
    with open(errors, "w") as err:
        emulator = subprocess.Popen(
            [str(bin_dir / "ocsbench"), "device", "emulate", "--transport", "tcp"],
            stdout=subprocess.PIPE,
            stderr=err,
            text=True,
            env=env,
            cwd=work,
        )
    try:
        # (the first line once the firmware is built in the cache: within a bound)
        ready, _, _ = select.select([emulator.stdout], [], [], 300)
        assert ready, f"no URL within 300 s: {errors.read_text()}"
        url = emulator.stdout.readline().strip()
        assert url.startswith("socket://127.0.0.1:"), errors.read_text()
        built = list(Path(env["XDG_CACHE_HOME"]).glob("ocs-bench/firmware-*/host/ocs-device-host"))
        assert built, "the host firmware is built in the user's cache"
        pushed = run(
            installed, "device", "push", "--port", url, "--range", "11000", "--wind", "8", "--json"
        )
        assert pushed.returncode == 0, pushed.stderr
        assert json.loads(pushed.stdout)["committed"] is True
        verified = run(
            installed, "device", "verify", "--port", url, "--range", "11000", "--wind", "8"
        )
        assert verified.returncode == 0, verified.stdout + verified.stderr
        assert "the unit holds this configuration" in verified.stdout
    finally:
        emulator.terminate()
        emulator.wait(10)
    firmware = site_packages(installed) / "device" / "firmware"
    assert (firmware / "Makefile").is_file() and not (firmware / "build").exists()
    # The core, as the Arduino library it is; its header is built as carried, even
    # when the spec.py beside it is newer (no clone here to generate it from).
    assert (firmware / "OcsCore" / "library.properties").is_file()
    assert (firmware / "OcsCore" / "src" / "OcsCore.h").is_file()
    os.utime(firmware.parent / "spec.py")
    planned = subprocess.run(
        ["make", "-n", "-C", str(firmware), "host", "BUILD=/nowhere"],
        capture_output=True,
        text=True,
        env=env,
        timeout=60,
    )
    assert planned.returncode == 0 and "device.codegen" not in planned.stdout, planned.stderr


def test_the_installed_server_serves_the_dashboard_and_keeps_its_data_in_the_users_folder(
    installed,
):
    bin_dir, env, work = installed
    port = free_port()
    server = subprocess.Popen(
        [str(bin_dir / "ocsbench"), "serve", "--port", str(port)],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        cwd=work,
        env={**env, "OCS_VISER_PORT": str(free_port())},
    )
    try:
        deadline = time.monotonic() + 60
        while True:
            try:
                with urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=5) as page:
                    html = page.read().decode()
                break
            except OSError:
                assert server.poll() is None, server.stdout.read()
                assert time.monotonic() < deadline, "the server did not come up"
                time.sleep(0.2)
        assert "<title>" in html and "launch-form" in html
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/js/launch.js", timeout=5) as js:
            assert js.status == 200
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/api/v1/health", timeout=5) as r:
            assert json.loads(r.read())["status"] == "ok"
        # the manual, built by the wheel's build and carried in it
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/guide/", timeout=5) as guide:
            assert "OCS Bench manual" in guide.read().decode()
        url = f"http://127.0.0.1:{port}/guide/tasks/pairing-and-flashing/"
        with urllib.request.urlopen(url, timeout=5) as task:
            assert task.status == 200
    finally:
        server.terminate()
        server.wait(15)
    assert (Path(env["XDG_DATA_HOME"]) / "ocs-bench" / "ocs-bench.sqlite3").is_file()
    assert list(work.iterdir()) == [], "nothing is written into the working folder"


def test_a_checkout_keeps_its_own_paths():
    """In the clone the database of `make run` is data/ and the firmware builds in its
    tree (the tests and the Makefile's targets find them there)."""
    from device.emulator import FIRMWARE, build_dir

    assert build_dir() == FIRMWARE / "build"
    makefile = (ROOT / "Makefile").read_text()
    assert 'OCS_DATABASE_URL="$${OCS_DATABASE_URL:-sqlite:///data/ocs-bench.sqlite3}"' in makefile
    assert os.path.isdir(ROOT / "app" / "static")


@pytest.mark.parametrize(
    ("args", "line"),
    [
        (
            ["table2", "--plot", "t.png"],
            "--plot needs matplotlib, which is not installed: pip install 'ocs-bench[plot]'",
        ),
        (
            ["montecarlo", "--flights", "10", "--scheduler", "tcp://127.0.0.1:1"],
            "--scheduler needs distributed, which is not installed: pip install 'ocs-bench[dask]'",
        ),
    ],
)
def test_a_command_that_needs_an_extra_names_it(installed, args, line):
    """The default install is the field tool: plotting and Dask are extras."""
    done = run(installed, *args)
    assert done.returncode == 2
    assert done.stderr == f"ocsbench {args[0]}: error: {line}\n"


def test_import_sim_pulls_no_server_package(installed):
    bin_dir, env, work = installed
    done = subprocess.run(
        [
            str(bin_dir / "python"),
            "-c",
            "import sys, sim; print(' '.join(sorted({m.split('.')[0] for m in sys.modules})))",
        ],
        capture_output=True,
        text=True,
        env=env,
        cwd=work,
        timeout=60,
    )
    loaded = set(done.stdout.split())
    assert "sim" in loaded
    server = {
        "fastapi",
        "starlette",
        "uvicorn",
        "viser",
        "serial",
        "zeroconf",
        "httpx",
        "websockets",
        "pydantic_settings",
        "psutil",
        "segno",
        "matplotlib",
        "distributed",
        "app",
        "device",
    }
    assert loaded.isdisjoint(server), loaded & server
