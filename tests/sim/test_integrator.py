import math

import pytest

from sim._integrator import ErrorControl, hermite, integrate


def test_exponential_decay_to_the_tolerance():
    tol = ErrorControl(rtol=1e-10, atol=[1e-12])
    seg = integrate(lambda t, y: [-0.5 * y[0]], 0.0, [1.0], 10.0, tol, 0.1)
    assert seg.ts[-1] == 10.0
    assert seg.ys[-1][0] == pytest.approx(math.exp(-5.0), rel=1e-8)


def test_lands_exactly_on_t_end():
    tol = ErrorControl(rtol=1e-6, atol=[1e-9, 1e-9])
    seg = integrate(lambda t, y: [y[1], -y[0]], 0.0, [0.0, 1.0], 1.67, tol, 0.3)
    assert seg.ts[-1] == 1.67
    assert seg.ys[-1][0] == pytest.approx(math.sin(1.67), abs=1e-6)


def test_locates_a_downward_zero_crossing():
    # A vacuum projectile: y = v t - g t^2 / 2 lands at 2 v / g; starting at y = 0 going up
    # must not count as a crossing.
    g, v, u = 9.80665, 100.0, 50.0
    tol = ErrorControl(rtol=1e-9, atol=[1e-9] * 3)
    seg = integrate(lambda t, s: [u, -g, s[1]], 0.0, [0.0, v, 0.0], 1e3, tol, 0.5, (2,))
    t_land = 2 * v / g
    assert seg.event == 0
    assert seg.ts[-1] == pytest.approx(t_land, abs=1e-9)
    assert seg.ys[-1][0] == pytest.approx(u * t_land, abs=1e-6)
    assert abs(seg.ys[-1][2]) < 1e-8


def test_hermite_is_exact_for_cubics():
    def p(t):
        return 2 * t**3 - t**2 + 3 * t - 1

    def dp(t):
        return 6 * t**2 - 2 * t + 3

    for t in (0.3, 1.1, 1.9):
        assert hermite(0.2, p(0.2), dp(0.2), 2.0, p(2.0), dp(2.0), t) == pytest.approx(p(t))
