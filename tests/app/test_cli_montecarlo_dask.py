"""Monte Carlo on a Dask cluster gives the local run's numbers for the same seed."""

import json

import pytest
from distributed import LocalCluster

from app.cli import main
from app.cli.montecarlo import dask_map
from sim import FlightConfig
from sim.montecarlo import Dispersion, run_montecarlo

pytestmark = pytest.mark.slow  # a Dask cluster of two processes; a 10 s connect timeout


@pytest.fixture(scope="module")
def cluster():
    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as c:
        yield c


def test_dask_and_local_runs_are_identical(cluster):
    from distributed import Client

    config = FlightConfig(wind_mps=10.0, reference_wind_mps=10.0, correction=True)
    dispersion = Dispersion(flights=900, seed=7, chunk_flights=200)
    with Client(cluster) as client:
        on_dask = run_montecarlo(config, dispersion, dask_map(client))
    assert on_dask == run_montecarlo(config, dispersion)


def test_cli_scheduler_option(capsys, cluster):
    argv = ["montecarlo", "--flights", "400", "--seed", "3", "--json"]
    assert main([*argv, "--scheduler", cluster.scheduler_address]) == 0
    on_dask = json.loads(capsys.readouterr().out)
    assert main([*argv, "--workers", "1"]) == 0
    assert json.loads(capsys.readouterr().out) == on_dask


def test_unreachable_scheduler_is_one_line(capsys):
    assert main(["montecarlo", "--flights", "10", "--scheduler", "tcp://127.0.0.1:1"]) == 2
    err = capsys.readouterr().err
    assert "--scheduler: cannot reach tcp://127.0.0.1:1" in err and err.count("\n") == 1


def test_tune_on_dask_is_the_local_tuning(capsys, cluster):
    argv = [
        "tune",
        "--flights",
        "150",
        "--seed",
        "3",
        "--map-points",
        "2",
        "2",
        "--candidates",
        "6",
        "--json",
    ]
    assert main([*argv, "--scheduler", cluster.scheduler_address]) == 0
    on_dask = json.loads(capsys.readouterr().out)
    assert main([*argv, "--workers", "1"]) == 0
    assert json.loads(capsys.readouterr().out) == on_dask
    assert len(on_dask["candidates"]) == 6
