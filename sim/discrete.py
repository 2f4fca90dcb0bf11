"""The closed loop as the correction unit runs it: sampled at a fixed period.

Every `period_s` the unit reads its sensors, compares its f with the reference
f_m of that instant (from the RM, or from a device's sample stream) and sets the
fin command, held until the next sample (zero-order hold). Between samples the
rocket flies by RK4 (the step containing burnout split on it) while the fin lag
is solved exactly: alpha(tau) = u + (alpha_n - u) exp(-tau / T). Solving the lag
in closed form keeps a 0.2 s lag from limiting the step.

Vectorised over flights: every state is an array of N flights that share the
vehicle and the sample period; N = 1 for one hardware-in-the-loop flight.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .atmosphere import EXP_TROPOSPHERE, G0, H_TROPOPAUSE, LAPSE_TROPOSPHERE, RHO0, T0, density
from .config import FlightConfig
from .sensor_errors import SampledSensors, SensorErrors

DEFAULT_PERIOD_S = 0.01


def _density(y: np.ndarray) -> np.ndarray:
    """ISA density for arrays; the troposphere in closed form, other layers per value."""
    theta = 1.0 + (LAPSE_TROPOSPHERE / T0) * y
    rho = RHO0 * np.power(np.maximum(theta, 1e-9), EXP_TROPOSPHERE - 1.0)
    high = y >= H_TROPOPAUSE
    if np.any(high):
        rho[high] = [density(v) for v in y[high]]
    return rho


@dataclass
class LoopState:
    """N flights at one sample instant."""

    t: float
    v: np.ndarray
    gamma: np.ndarray
    x: np.ndarray
    y: np.ndarray
    alpha: np.ndarray
    landed: np.ndarray  # bool
    range_m: np.ndarray  # NaN until landed
    landing_time_s: np.ndarray


class SampledLoop:
    """The loop of `config` (vehicle, pitch, loop gains) for winds `wind_mps` (N)."""

    def __init__(
        self,
        config: FlightConfig,
        wind_mps,
        period_s: float = DEFAULT_PERIOD_S,
        sensors: SensorErrors | None = None,
        *,
        pitch_rad=None,
        launch_speed_mps=None,
        thrust_factor=None,
    ):
        """Per-flight launch dispersion (arrays of N, or None for the config's value):
        the actual gamma0, speed off the launcher and a factor on the thrust. The
        reference the loop follows stays the configuration's nominal flight."""
        if not 0 < period_s <= 0.1:
            raise ValueError(f"period_s: must be in (0, 0.1] s, got {period_s}")
        self.config, self.period_s = config, period_s
        self._steps = 0
        self.wind = np.atleast_1d(np.asarray(wind_mps, dtype=float))
        v = config.vehicle
        area = v.reference_area_m2
        self._drag, self._lift = area * v.drag_coefficient, area * v.lift_slope_per_rad
        loop = config.loop
        self._gain = loop.gain_rad_per_m if config.correction else 0.0
        self._limit, self._tau = loop.alpha_limit_rad, loop.time_constant_s
        n = len(self.wind)
        self.sensors = (
            None if sensors is None or sensors.ideal else SampledSensors(sensors, n, period_s)
        )
        full = np.full

        def per_flight(values, default):
            return full(n, default, dtype=float) if values is None else np.array(values, float)

        self._thrust = v.thrust_n * per_flight(thrust_factor, 1.0)
        self.sensed_f = np.zeros(n)  # the distance the unit sensed at the last sample
        self.state = LoopState(
            0.0, per_flight(launch_speed_mps, v.launch_speed_mps),
            per_flight(pitch_rad, config.pitch_rad), np.zeros(n),
            np.zeros(n), np.zeros(n), np.zeros(n, bool), full(n, np.nan), full(n, np.nan),
        )  # fmt: skip

    def _rates(self, t, s, alpha, burning):
        v, gamma, _, y = s[0], s[1], s[2], s[3]
        veh = self.config.vehicle
        mass = veh.mass_kg - veh.mass_flow_kgps * t if burning else veh.burnout_mass_kg
        thrust = self._thrust if burning else 0.0
        cg, sg = np.cos(gamma), np.sin(gamma)
        va = v + self.wind * cg
        q = 0.5 * _density(y) * va * np.abs(va)
        out = np.empty((4, len(v)))
        if self._gain == 0.0:  # uncorrected: alpha stays 0, no fin terms to compute
            out[0] = (thrust - q * self._drag) / mass - G0 * sg
            out[1] = -G0 * cg / v
        else:
            out[0] = (thrust * np.cos(alpha) - q * self._drag) / mass - G0 * sg
            out[1] = (q * self._lift * alpha + thrust * np.sin(alpha)) / (mass * v) - G0 * cg / v
        out[2] = v * cg
        out[3] = v * sg
        return out

    def _rk4(self, t, h, s, alpha_at, burning):
        k1 = self._rates(t, s, alpha_at(0.0), burning)
        k2 = self._rates(t + h / 2, s + h / 2 * k1, alpha_at(h / 2), burning)
        k3 = self._rates(t + h / 2, s + h / 2 * k2, alpha_at(h / 2), burning)
        k4 = self._rates(t + h, s + h * k3, alpha_at(h), burning)
        return s + h / 6 * (k1 + 2 * (k2 + k3) + k4), k1, k4

    def command(self, f_m: float) -> np.ndarray:
        """The fin command from the sensors now and the reference f_m now. The distance
        the unit sensed is kept as `sensed_f` (what a recorder shows as f)."""
        st = self.state
        # The speed sensor integrated by the unit gives the true x plus its error.
        if self.sensors is None:
            self.sensed_f = np.hypot(st.x, st.y)
        else:
            self.sensors.integrate_speed(st.v * np.cos(st.gamma))
            x_unit = st.x + self.sensors.x_error
            self.sensed_f = np.hypot(x_unit, self.sensors.altitude(st.y))
        return np.clip(-self._gain * (self.sensed_f - f_m), -self._limit, self._limit)

    def step(self, f_m: float) -> LoopState:
        """Close the loop on f_m (the reference at this sample), fly one period."""
        st, h = self.state, self.period_s
        u = self.command(f_m)
        alpha0, tau = st.alpha.copy(), self._tau

        def alpha_at(dt):  # the lag's exact response to the held command
            return u + (alpha0 - u) * math.exp(-dt / tau)

        s0 = np.stack([st.v, st.gamma, st.x, st.y])
        self._steps += 1
        t0, tb = st.t, self.config.vehicle.burn_time_s
        t1 = self._steps * h  # counted, not accumulated: sample n is at exactly n * h
        if t0 < tb < t1:
            mid, _, _ = self._rk4(t0, tb - t0, s0, alpha_at, True)
            shift = tb - t0
            s1, _, _ = self._rk4(tb, t1 - tb, mid, lambda dt: alpha_at(shift + dt), False)
        else:
            s1, _, _ = self._rk4(t0, h, s0, alpha_at, t1 <= tb)
        alpha1 = alpha_at(h)
        flying = ~st.landed
        down = flying & (s1[3] < 0.0)
        if np.any(down):
            # Impact: linear in y between the samples (at 10 ms, within a few mm).
            frac = st.y[down] / (st.y[down] - s1[3][down])
            st.range_m[down] = st.x[down] + frac * (s1[2][down] - st.x[down])
            st.landing_time_s[down] = t0 + frac * h
            st.landed[down] = True
        keep = flying & ~down
        for name, row in zip(("v", "gamma", "x", "y"), s1):
            getattr(st, name)[keep] = row[keep]
        st.alpha[keep] = alpha1[keep]
        st.t = t1
        return st

    @property
    def done(self) -> bool:
        return bool(np.all(self.state.landed))
