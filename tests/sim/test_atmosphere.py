import numpy as np
import pytest

from sim import atmosphere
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


# The standard atmosphere's values to the bit, as the module gave them before its
# formulas moved into Air (float.hex: a refactor that changes one bit fails here).
BITS = [
    # altitude m, density, pressure, speed of sound
    (0.0, "0x1.399999e771772p+0", "0x1.8bcd000000000p+16", "0x1.544b42cc9d77cp+8"),
    (5000.0, "0x1.78e4231450202p-1", "0x1.a607c6c098bdbp+15", "0x1.40878664e9625p+8"),
    (11000.0, "0x1.74a6d3f4226e1p-2", "0x1.61a0290eaa6cdp+14", "0x1.2711ca539cbf1p+8"),
    (15000.0, "0x1.8ca4aab20c29ap-3", "0x1.78646c262812ap+13", "0x1.2711ca539cbf1p+8"),
    (25000.0, "0x1.434d9b3dde8fap-5", "0x1.39e089c5cb695p+11", "0x1.2a7479adec887p+8"),
    (-400.0, "0x1.45d21953585ddp+0", "0x1.9eef6e2da6705p+16", "0x1.55d366f9cc80bp+8"),
]


@pytest.mark.parametrize(("altitude", "rho", "p", "a"), BITS)
def test_the_standard_atmosphere_is_bit_for_bit_what_it_was(altitude, rho, p, a):
    assert atmosphere.density(altitude).hex() == rho
    assert atmosphere.density_array(np.array([altitude]))[0].hex() == rho
    assert atmosphere.pressure(altitude).hex() == p
    assert atmosphere.speed_of_sound(altitude).hex() == a
