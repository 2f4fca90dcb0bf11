"""The firmware's density polynomial (sim.density_fit) is the atmosphere's density."""

import numpy as np
import pytest

from sim import atmosphere, bounds, density_fit
from sim.weather import Site


def test_firmware_density_polynomial_matches_the_atmosphere():
    lo, hi = density_fit.DENSITY_FIT_LOW, density_fit.DENSITY_FIT_HIGH
    worst = max(
        abs(density_fit.density_fit(theta) / theta**density_fit.DENSITY_EXPONENT - 1.0)
        for theta in (lo + (hi - lo) * i / 20_000 for i in range(20_000))
    )
    assert worst < 2e-11


@pytest.mark.parametrize("altitude", [bounds.SITE_ALTITUDE_M.low, 0.0, bounds.SITE_ALTITUDE_M.high])
@pytest.mark.parametrize(
    "temperature", [bounds.GROUND_TEMPERATURE_C.low, 15.0, bounds.GROUND_TEMPERATURE_C.high]
)
def test_the_density_fit_holds_every_allowed_sites_troposphere(altitude, temperature):
    """From 500 m below the launcher to the tropopause, theta stays inside the fit, and
    the firmware's form (ground density x the polynomial of theta) is the site's air."""
    air = Site(site_altitude_m=altitude, ground_temperature_c=temperature).air()
    top = atmosphere.H_TROPOPAUSE - altitude
    for y in np.linspace(-500.0, top - 1e-6, 2_001):
        theta = 1.0 + (atmosphere.LAPSE_TROPOSPHERE / air.ground_temperature_k) * y
        assert density_fit.DENSITY_FIT_LOW <= theta < density_fit.DENSITY_FIT_HIGH
        firmware = air.ground_density * density_fit.density_fit(theta)
        assert firmware == pytest.approx(air.density(y), rel=2e-11)
