import pytest

from sim.atmosphere import altitude_from_pressure, density, pressure, temperature

# ISA table values at geopotential altitude (US Standard Atmosphere 1976).
ISA = [
    (0.0, 288.15, 101_325.0, 1.2250),
    (1_000.0, 281.65, 89_874.6, 1.1117),
    (5_000.0, 255.65, 54_019.9, 0.73612),
    (11_000.0, 216.65, 22_632.1, 0.36392),
    (15_000.0, 216.65, 12_044.6, 0.19367),
    (20_000.0, 216.65, 5_474.89, 0.088035),
    (30_000.0, 226.65, 1_171.87, 0.018012),
]


@pytest.mark.parametrize(("h", "t", "p", "rho"), ISA)
def test_matches_the_standard_table(h, t, p, rho):
    assert temperature(h) == pytest.approx(t, abs=0.01)
    assert pressure(h) == pytest.approx(p, rel=2e-4)
    assert density(h) == pytest.approx(rho, rel=3e-4)


@pytest.mark.parametrize("h", [-200.0, 0.0, 4_321.0, 10_999.0, 11_001.0, 19_000.0, 25_000.0])
def test_barometric_altitude_inverts_pressure(h):
    assert altitude_from_pressure(pressure(h)) == pytest.approx(h, abs=1e-6)


def test_density_is_continuous_at_the_layer_boundaries():
    for boundary in (11_000.0, 20_000.0):
        assert density(boundary - 1e-6) == pytest.approx(density(boundary + 1e-6), rel=1e-9)
