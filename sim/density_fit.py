"""The troposphere's density as a polynomial, for the firmware's reference model.

exp and log in soft-float cost ~30 double operations each on the Cortex-M3, a
degree-8 Horner sum 16. At a site (`sim.atmosphere.Air`) rho = rho_ground *
theta^(EXP - 1) with theta = T / T_ground = 1 + (lapse / T_ground) y below the
tropopause: the same function of theta for every site, so one fit serves them all.
`device.spec` puts its coefficients in the unit's table (and its CRC).
"""

from __future__ import annotations

import math

from .atmosphere import EXP_TROPOSPHERE

# Chebyshev interpolation of theta^(EXP - 1) on [DENSITY_FIT_LOW, DENSITY_FIT_HIGH],
# in u = (2 theta - (low + high)) / (high - low); relative error below 2e-11 (tested),
# and the interval holds every allowed site's troposphere from 500 m below the launcher
# up (tested). Outside it the firmware uses the exact layer formula.
DENSITY_FIT_LOW = 0.645
DENSITY_FIT_HIGH = 1.016
DENSITY_FIT_DEGREE = 8
DENSITY_EXPONENT = EXP_TROPOSPHERE - 1.0


def _density_polynomial() -> tuple[float, ...]:
    """Monomial coefficients (u^0 first) of the density fit."""
    n = DENSITY_FIT_DEGREE + 1
    lo, hi = DENSITY_FIT_LOW, DENSITY_FIT_HIGH
    nodes = [math.cos(math.pi * (k + 0.5) / n) for k in range(n)]
    values = [(((hi - lo) * u + (hi + lo)) / 2) ** DENSITY_EXPONENT for u in nodes]
    cheb = [
        (1 if j == 0 else 2)
        / n
        * sum(v * math.cos(j * math.pi * (k + 0.5) / n) for k, v in enumerate(values))
        for j in range(n)
    ]
    # Chebyshev to monomial: T0 = 1, T1 = u, T(j+1) = 2u T(j) - T(j-1).
    t_prev, t_cur = [1.0] + [0.0] * (n - 1), [0.0, 1.0] + [0.0] * (n - 2)
    mono = [cheb[0] * c for c in t_prev]
    mono = [m + cheb[1] * c for m, c in zip(mono, t_cur)]
    for j in range(2, n):
        t_next = [2 * (t_cur[i - 1] if i else 0.0) - t_prev[i] for i in range(n)]
        mono = [m + cheb[j] * c for m, c in zip(mono, t_next)]
        t_prev, t_cur = t_cur, t_next
    return tuple(mono)


DENSITY_POLYNOMIAL = _density_polynomial()
# u = theta * scale + offset: a multiply, not a divide (~580 instructions in soft-float).
DENSITY_FIT_SCALE = 2.0 / (DENSITY_FIT_HIGH - DENSITY_FIT_LOW)
DENSITY_FIT_OFFSET = -(DENSITY_FIT_LOW + DENSITY_FIT_HIGH) / (DENSITY_FIT_HIGH - DENSITY_FIT_LOW)


def density_fit(theta: float) -> float:
    """The firmware's theta^(EXP - 1) in the troposphere, evaluated as it does (Horner
    in u); the density is the ground density times it."""
    u = theta * DENSITY_FIT_SCALE + DENSITY_FIT_OFFSET
    p = 0.0
    for c in reversed(DENSITY_POLYNOMIAL):
        p = p * u + c
    return p
