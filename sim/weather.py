"""The weather a flight meets: the launch site's air and a wind profile.

`Site`: the launcher's altitude and the ground temperature and pressure, from which
`sim.atmosphere.Air` builds the shifted standard atmosphere. `WindProfile`: the range
wind against height above the launcher (> 0 a headwind), linear between its rows and
held beyond the ends; a constant wind is one row. Both arrive here as numbers: the
CSV a profile comes from is read in `app`.

`ProfileDispersion` is the Monte Carlo's model of a forecast's error along altitude:
a first-order Gauss-Markov process in height, covariance sigma^2 exp(-|dh| / L), so
neighbouring heights err alike and layers L apart are nearly independent. It is
drawn on a grid of L / 8, started from its stationary spread at the ground; linear
between the grid's levels, so midway between two the variance is (1 + e^(-1/8)) / 2
= 0.94 of sigma^2 (exact on the levels).
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from pydantic import BaseModel, ConfigDict, model_validator

from . import bounds as b
from ._arrays import FloatArray, IndexArray
from ._types import Real
from .atmosphere import Air, isa_pressure_hpa, isa_temperature_c, site_air
from .motor import Table


class Site(BaseModel):
    """The launch site's air; the defaults are the standard atmosphere at sea level."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    site_altitude_m: Real = b.SITE_ALTITUDE_M.field(
        0.0, description="the launcher, above sea level"
    )
    ground_temperature_c: Real | None = b.GROUND_TEMPERATURE_C.field(
        None, description="the air at the launcher; None: the standard atmosphere's there"
    )
    ground_pressure_hpa: Real | None = b.GROUND_PRESSURE_HPA.field(
        None, description="the station pressure; None: the standard atmosphere's there"
    )

    @model_validator(mode="after")
    def _a_real_site(self) -> Site:
        if self.ground_pressure_hpa is not None:
            problem = b.site_problem(
                self.site_altitude_m,
                self.ground_pressure_hpa,
                isa_pressure_hpa(self.site_altitude_m),
            )
            if problem:
                raise ValueError(problem)
        return self

    @property
    def temperature_c(self) -> float:
        """The ground temperature the flight flies (the standard's when not given)."""
        t = self.ground_temperature_c
        return isa_temperature_c(self.site_altitude_m) if t is None else t

    @property
    def pressure_hpa(self) -> float:
        p = self.ground_pressure_hpa
        return isa_pressure_hpa(self.site_altitude_m) if p is None else p

    def air(self) -> Air:
        return site_air(self.site_altitude_m, self.temperature_c, self.pressure_hpa)

    def summary(self) -> dict[str, float]:
        """The air as every answer names it (the standard's values filled in)."""
        return {
            "site_altitude_m": self.site_altitude_m,
            "ground_temperature_c": self.temperature_c,
            "ground_pressure_hpa": self.pressure_hpa,
        }


class WindProfile(BaseModel):
    """The range wind against height above the launcher, > 0 a headwind."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    altitudes_m: tuple[Real, ...]
    winds_mps: tuple[Real, ...]

    @model_validator(mode="after")
    def _a_profile(self) -> WindProfile:
        problem = b.curve_problem(
            "altitudes_m",
            self.altitudes_m,
            "winds_mps",
            self.winds_mps,
            b.WIND_MPS,
            argument=b.PROFILE_ALTITUDE_M,
            minimum_points=1,
        )
        if problem:
            raise ValueError(problem)
        return self

    @classmethod
    def constant(cls, wind_mps: float) -> WindProfile:
        return cls(altitudes_m=(0.0,), winds_mps=(wind_mps,))

    @property
    def constant_mps(self) -> float | None:
        """The wind when it is the same at every height (one row, or all rows equal)."""
        first = self.winds_mps[0]
        return first if all(w == first for w in self.winds_mps) else None

    def shifted(self, delta_mps: float) -> WindProfile:
        """Every row plus delta (Table 2's Delta Vw at every level), validated."""
        return WindProfile(
            altitudes_m=self.altitudes_m, winds_mps=tuple(w + delta_mps for w in self.winds_mps)
        )

    def law(self) -> float | Table:
        """What the integrators call: a float for a constant wind (today's arithmetic,
        to the bit), else the Table (a float or an array of heights in)."""
        constant = self.constant_mps
        return float(constant) if constant is not None else _table(self.altitudes_m, self.winds_mps)

    def at(self, y: float) -> float:
        law = self.law()
        return law if isinstance(law, float) else law(y)


@lru_cache(maxsize=64)
def _table(altitudes: tuple[float, ...], winds: tuple[float, ...]) -> Table:
    return Table(altitudes, winds)


class ProfileDispersion:
    """N flights' winds: the reference law (a constant or a profile) + a per-flight
    offset (today's wind sigma) + a Gauss-Markov part along height (`sigma_mps`,
    correlation height `correlation_m`), clipped to the wind bounds. Called with the
    flights' heights (an array of N), it returns their winds."""

    def __init__(
        self,
        reference: WindProfile,
        offsets: FloatArray,
        sigma_mps: float,
        correlation_m: float,
        top_m: float,
        rng: np.random.Generator,
    ):
        n = len(offsets)
        self.reference = reference.law()
        self.offsets = offsets
        self.spacing = correlation_m / 8.0
        levels = max(2, math.ceil(top_m / self.spacing) + 1)
        rho = math.exp(-self.spacing / correlation_m)
        grid = np.empty((n, levels))
        grid[:, 0] = sigma_mps * rng.standard_normal(n)
        innovation = sigma_mps * math.sqrt(1.0 - rho * rho)
        for k in range(1, levels):
            grid[:, k] = rho * grid[:, k - 1] + innovation * rng.standard_normal(n)
        self.grid: FloatArray = grid
        self._rows = np.arange(n)
        self._last = levels - 1

    def varying(self, y: FloatArray) -> FloatArray:
        """The Gauss-Markov part at each flight's height (held beyond the grid)."""
        u = np.clip(y / self.spacing, 0.0, float(self._last))
        k: IndexArray = np.minimum(u.astype(np.intp), self._last - 1)
        frac = u - k
        low: FloatArray = self.grid[self._rows, k]  # (indexing by arrays is typed Any)
        return low + frac * (self.grid[self._rows, k + 1] - low)

    def __call__(self, y: FloatArray) -> FloatArray:
        ref = self.reference
        base = ref if isinstance(ref, float) else ref(y)
        wind = base + self.offsets + self.varying(y)
        return np.clip(wind, b.WIND_MPS.low, b.WIND_MPS.high)
