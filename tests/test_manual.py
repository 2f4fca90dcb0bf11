"""The manual's pages (docs/) say what the code does: its Python example runs, its tables
are the definitions' and the model's, its figures are re-found, every image it shows is
in the repository."""

import re
from pathlib import Path

import pytest

from app.resources import EXAMPLES_DIR

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
README = ROOT / "README.md"


def page(name: str) -> str:
    """A page of the manual, by its path under docs/."""
    return (DOCS / name).read_text(encoding="utf-8")


def test_the_python_example_runs():
    blocks = re.findall(r"```python\n(.*?)```", page("reference/python.md"), re.S)
    assert blocks, "the manual shows the Python API"
    for block in blocks:
        namespace: dict = {}
        exec(compile(block, "docs/reference/python.md", "exec"), namespace)
    assert namespace["result"].range_m > 11_000


def test_the_table_of_bounds_is_the_definition():
    from sim.bounds import markdown_table

    assert markdown_table() in page("reference/bounds.md"), (
        "docs/reference/bounds.md's table is stale: paste sim.bounds.markdown_table()"
    )


def test_every_image_the_manual_and_the_readme_show_is_in_the_repository():
    shown = 0
    for source in [README, *sorted(DOCS.rglob("*.md"))]:
        text = source.read_text(encoding="utf-8")
        images = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text) + re.findall(
            r'<img src="([^"]+)"', text
        )
        for image in images:
            path = (source.parent / image).resolve()
            assert path.is_file(), f"{source.name} shows {image}, which is not in the repository"
            assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", f"{image} is not a PNG"
            shown += 1
    assert shown >= 9, "the README and Getting started show the three screenshots, and more"


def test_the_model_error_table_is_what_the_study_gives():
    from sim.model_error import markdown_table, model_error

    assert markdown_table(model_error()) in page("science/wind-models.md"), (
        "docs/science/wind-models.md's model-error table is stale: paste "
        "`ocsbench model-error`'s table"
    )


def weather_table() -> str:
    """The table of what the weather changes on the default vehicle (its page)."""
    from app.curve_files import parse_wind_csv
    from sim import FlightConfig, Site, simulate, solve_pitch

    forecast = parse_wind_csv((EXAMPLES_DIR / "wind-forecast.csv").read_text(), "f")
    hot_high = Site(site_altitude_m=2_500.0, ground_temperature_c=35.0, ground_pressure_hpa=765.0)
    base = simulate(FlightConfig()).range_m

    def change(**fields) -> str:
        return f"{simulate(FlightConfig(**fields)).range_m - base:+,.0f} m".replace("-", "−")

    pitches = [
        solve_pitch(11_000.0, 10.0).pitch_rad,
        solve_pitch(11_000.0, 10.0, site=hot_high).pitch_rad,
        solve_pitch(11_000.0, None, wind_profile=forecast).pitch_rad,
    ]
    met = FlightConfig(wind_profile=forecast.shifted(6.0), reference_wind_profile=forecast)
    uncorrected = simulate(met)
    corrected = simulate(met.model_copy(update={"correction": True}))
    target = corrected.reference_range_m

    def miss(r) -> str:
        return f"{r.range_m - target:+,.0f} m".replace("-", "−")

    rows = [
        "| input | range change |",
        "|---|---|",
        f"| site at 1,500 m (the standard atmosphere's air there) | "
        f"{change(site=Site(site_altitude_m=1_500.0))} |",
        f"| ground at +35 °C / −20 °C (sea level, 1013.25 hPa) | "
        f"{change(site=Site(ground_temperature_c=35.0))} / "
        f"{change(site=Site(ground_temperature_c=-20.0))} |",
        f"| ground pressure 985 hPa (sea level, 15 °C) | "
        f"{change(site=Site(ground_pressure_hpa=985.0))} |",
        f"| a hot high site: 2,500 m, 35 °C, 765 hPa | {change(site=hot_high)} |",
        f"| `app/examples/wind-forecast.csv` (6–14 m/s by height) in place of 10 m/s | "
        f"{change(wind_profile=forecast)} |",
        "| γ0 for 11,000 m: standard, 10 m/s / the hot high site / the forecast profile | "
        + " / ".join(f"{p:.5f}" for p in pitches)
        + " rad |",
        f"| the rocket meets the forecast + 6 m/s at every level, the RM flies the forecast: "
        f"miss without / with correction | {miss(uncorrected)} / {miss(corrected)} |",
    ]
    return "\n".join(rows)


def test_the_weather_table_is_what_the_model_gives():
    assert weather_table() in page("tasks/site-air-and-wind.md"), (
        "docs/tasks/site-air-and-wind.md's weather table is stale: paste "
        "tests.test_manual.weather_table()"
    )


def tuning_rows() -> list[list[str]]:
    """The cells of the tuning table ('What tuning finds')."""
    text = page("tasks/tuning.md")
    block = text.split("| wind model (rockets and RM) |", 1)[1].split("\n\n", 1)[0]
    return [[c.strip(" *") for c in line.strip("|").split("|")] for line in block.splitlines()[2:]]


@pytest.mark.slow
def test_the_tuning_table_is_re_found_by_montecarlo():
    """Each number of the table, flown again with `montecarlo`'s code and the same seed:
    the default loop's, no correction's and the tuned loop's (from its gains as
    printed: the tuner reports 4 significant figures and what they fly) exactly."""
    from sim import CorrectionLoop, FlightConfig
    from sim.montecarlo import Dispersion, run_montecarlo

    rows = tuning_rows()
    assert [r[0] for r in rows] == ["the study's", "air-relative"]
    for row, model in zip(rows, ("study", "relative"), strict=True):
        metres = [float(c.removesuffix(" m").replace(",", "")) for c in row[1:4]]
        k, t = (float(v.split()[0]) for v in row[4].split(", "))
        config = FlightConfig(
            wind_mps=10.0, reference_wind_mps=10.0, correction=True, wind_model=model
        )
        cases = Dispersion(flights=2_000, seed=1)
        default = run_montecarlo(config, cases)
        assert round(default.uncorrected.p95_abs_m, 1) == metres[0], (model, default.uncorrected)
        assert round(default.corrected.p95_abs_m, 1) == metres[1], (model, default.corrected)
        tuned = CorrectionLoop(gain_rad_per_m=k, time_constant_s=t)
        again = run_montecarlo(config.model_copy(update={"loop": tuned}), cases)
        assert round(again.corrected.p95_abs_m, 1) == metres[2], (model, again.corrected)
        assert metres[2] < metres[1] < metres[0]
