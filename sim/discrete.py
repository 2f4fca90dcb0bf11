"""The closed loop as the correction unit runs it: sampled at a fixed period.

Every `period_s` the unit reads its sensors, compares its f with the reference
f_m of that instant (from the RM, or from a device's sample stream) and sets the
fin command, held until the next sample (zero-order hold). Between samples the
rocket flies by RK4 (a step containing a knot of the motor, a thrust curve's point
or the burnout, split on it) while the fin lag
is solved exactly: alpha(tau) = u + (alpha_n - u) exp(-tau / T). Solving the lag
in closed form keeps a 0.2 s lag from limiting the step.

Vectorised over flights: every state is an array of N flights that share the
vehicle and the sample period. One flight (N = 1, a hardware-in-the-loop run) is
stepped on Python floats instead: numpy's per-call cost made its step 0.2-0.7 ms,
too slow for a 1 kHz unit. Both go through the same code (sim._equations and the
component-wise RK4 below); only the library of the sines and the density differs.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from types import SimpleNamespace
from typing import TYPE_CHECKING

import numpy as np

from ._arrays import BoolArray, FloatArray, FloatOrArray
from ._equations import path_rates
from .bounds import SAMPLE_PERIOD_S
from .config import FlightConfig
from .sensor_errors import SampledSensors, SensorErrors

if TYPE_CHECKING:
    from .atmosphere import Air
    from .motor import MotorPiece
    from .weather import ProfileDispersion

DEFAULT_PERIOD_S = 0.01


def _library(one: bool, air: Air) -> SimpleNamespace:
    """The functions of one flight on floats, or of a batch on arrays."""
    if one:
        return SimpleNamespace(
            cos=math.cos,
            sin=math.sin,
            sqrt=math.sqrt,
            density=air.density,
            sound=air.speed_of_sound,
        )
    return SimpleNamespace(
        cos=np.cos,
        sin=np.sin,
        sqrt=np.sqrt,
        density=air.density_array,
        sound=air.speed_of_sound_array,
    )


def _axpy(s: list[FloatOrArray], h: float, k: list[FloatOrArray]) -> list[FloatOrArray]:
    """s + h * k, component by component (each a float or an array)."""
    return [si + h * ki for si, ki in zip(s, k, strict=True)]


@dataclass
class LoopState:
    """N flights at one sample instant."""

    t: float
    v: FloatArray
    gamma: FloatArray
    x: FloatArray
    y: FloatArray
    alpha: FloatArray
    landed: BoolArray
    range_m: FloatArray  # NaN until landed
    landing_time_s: FloatArray


class SampledLoop:
    """The loop of `config` (vehicle, pitch, loop gains, site air) for winds `wind_mps`:
    N constants, or a function of the flights' heights (a `weather.ProfileDispersion`
    for a batch; for one flight, the config's own profile is flown when `wind_mps` is
    None)."""

    def __init__(
        self,
        config: FlightConfig,
        wind_mps: float | Sequence[float] | FloatArray | ProfileDispersion | None,
        period_s: float = DEFAULT_PERIOD_S,
        sensors: SensorErrors | None = None,
        *,
        pitch_rad: Sequence[float] | FloatArray | None = None,
        launch_speed_mps: Sequence[float] | FloatArray | None = None,
        thrust_factor: Sequence[float] | FloatArray | None = None,
    ) -> None:
        """Per-flight launch dispersion (arrays of N, or None for the config's value):
        the actual gamma0, speed off the launcher and a factor on the thrust. The
        reference the loop follows stays the configuration's nominal flight."""
        if not SAMPLE_PERIOD_S.accepts(period_s):
            raise ValueError(f"period_s: {SAMPLE_PERIOD_S.refusal(f'{period_s:g}')}")
        self.config, self.period_s = config, period_s
        self._steps = 0
        # the winds as a function of height, when they vary
        self._wind_at: Callable[[FloatOrArray], FloatOrArray] | None = None
        batch = callable(wind_mps)  # a dispersion's winds: arrays, however many flights
        if wind_mps is None:
            law = config.rocket_wind().law()
            wind_mps = law if isinstance(law, float) else 0.0
            self._wind_at = None if isinstance(law, float) else law
        elif callable(wind_mps):
            self._wind_at, wind_mps = wind_mps, np.zeros(len(wind_mps.offsets))
        self.wind = np.atleast_1d(np.asarray(wind_mps, dtype=float))
        v = config.vehicle
        self._drag, self._table = v.drag_area_m2, v.drag_table()
        self._lift = v.reference_area_m2 * v.lift_slope_per_rad
        self._relative = config.wind_model == "relative"
        self._gain = config.loop.gain_rad_per_m if config.correction else 0.0
        # Built once: the loop law (0 gain when not engaged) and the motor's pieces.
        self._commanded = config.loop.command_law(self._gain)
        self._pieces = config.motor().pieces
        self._piece = 0  # the piece the last sample was in
        n = len(self.wind)
        self._one = n == 1 and not batch  # one flight on floats (math, not numpy)
        self._lib = _library(self._one, config.site.air())
        self.wind_value = float(self.wind[0]) if self._one else self.wind
        self.sensors = (
            None
            if sensors is None or sensors.ideal
            else SampledSensors(sensors, n, period_s, config.site.air())
        )
        full = np.full

        def per_flight(values: Sequence[float] | FloatArray | None, default: float) -> FloatArray:
            return full(n, default, dtype=float) if values is None else np.array(values, float)

        factor = per_flight(thrust_factor, 1.0)
        self._thrust_factor = float(factor[0]) if self._one else factor
        self.sensed_f = np.zeros(n)  # the distance the unit sensed at the last sample
        self.last_command = 0.0  # the fin command held over the last period
        self.state = LoopState(
            0.0,
            per_flight(launch_speed_mps, v.launch_speed_mps),
            per_flight(pitch_rad, config.pitch_rad),
            np.zeros(n),
            np.zeros(n),
            np.zeros(n),
            np.zeros(n, bool),
            full(n, np.nan),
            full(n, np.nan),
        )

    def _rates(
        self, t: float, s: list[FloatOrArray], alpha: FloatOrArray, motor: MotorPiece
    ) -> list[FloatOrArray]:
        """[dV, dgamma, dx, dy] for the state components s = [v, gamma, x, y]."""
        v, gamma, _, y = s
        lib = self._lib
        cg, sg = lib.cos(gamma), lib.sin(gamma)
        thrust = self._thrust_factor * (motor.thrust_n if motor.steady else motor.thrust(t))
        rho = lib.density(y)
        table = self._table
        sound = None if table is None else lib.sound(y)
        wind = self.wind_value if self._wind_at is None else self._wind_at(y)
        if self._gain == 0.0:  # uncorrected: alpha stays 0, no fin terms to compute
            dv, dgamma = path_rates(
                self._relative,
                v,
                cg,
                sg,
                rho,
                wind,
                thrust,
                motor.mass(t),
                self._drag,
                self._lift,
                sqrt=lib.sqrt,
                drag_table=table,
                sound=sound,
            )
        else:
            dv, dgamma = path_rates(
                self._relative,
                v,
                cg,
                sg,
                rho,
                wind,
                thrust,
                motor.mass(t),
                self._drag,
                self._lift,
                alpha,
                lib.cos(alpha),
                lib.sin(alpha),
                lib.sqrt,
                drag_table=table,
                sound=sound,
            )
        return [dv, dgamma, v * cg, v * sg]

    def _rk4(
        self,
        t: float,
        h: float,
        s: list[FloatOrArray],
        alpha_at: Callable[[float], FloatOrArray],
        motor: MotorPiece,
    ) -> list[FloatOrArray]:
        k1 = self._rates(t, s, alpha_at(0.0), motor)
        k2 = self._rates(t + h / 2, _axpy(s, h / 2, k1), alpha_at(h / 2), motor)
        k3 = self._rates(t + h / 2, _axpy(s, h / 2, k2), alpha_at(h / 2), motor)
        k4 = self._rates(t + h, _axpy(s, h, k3), alpha_at(h), motor)
        return [si + h / 6 * (a + 2 * (b + c) + d) for si, a, b, c, d in zip(s, k1, k2, k3, k4)]

    def command(self, f_m: float, components: list[FloatOrArray] | None = None) -> FloatOrArray:
        """The fin command from the sensors now and the reference f_m now. The distance
        the unit sensed is kept as `sensed_f` (what a recorder shows as f).
        `components`: the state's [v, gamma, x, y] when the caller has them."""
        st = self.state
        # The speed sensor integrated by the unit gives the true x plus its error.
        if self.sensors is None:
            x, y = (components or self._components(st))[2:]
            # sqrt of the squares, not hypot: math's and numpy's hypot differ in the
            # last bit, their square roots do not.
            sensed = self._lib.sqrt(x * x + y * y)
        else:
            self.sensors.integrate_speed(st.v * np.cos(st.gamma))
            x_unit = st.x + self.sensors.x_error
            sensed = np.hypot(x_unit, self.sensors.altitude(st.y))
            sensed = float(sensed[0]) if self._one else sensed
        self.sensed_f[:] = sensed
        return self._commanded(sensed - f_m)

    def _components(self, st: LoopState) -> list[FloatOrArray]:
        if self._one:
            return [float(st.v[0]), float(st.gamma[0]), float(st.x[0]), float(st.y[0])]
        return [st.v, st.gamma, st.x, st.y]

    def step(self, f_m: float) -> LoopState:
        """Close the loop on f_m (the reference at this sample), fly one period."""
        st, h = self.state, self.period_s
        s0 = self._components(st)
        u = self.last_command = self.command(f_m, s0)
        alpha0 = float(st.alpha[0]) if self._one else st.alpha.copy()
        lag = self.config.loop.lag_response

        def alpha_at(dt: float) -> FloatOrArray:  # the lag's exact response to the held command
            return lag(alpha0, u, dt)

        self._steps += 1
        t0 = st.t
        t1 = self._steps * h  # counted, not accumulated: sample n is at exactly n * h
        pieces, i = self._pieces, self._piece
        while t0 >= pieces[i].end_s:
            i += 1
        if pieces[i].end_s >= t1:  # no knot inside the period (almost every step)
            s1 = self._rk4(t0, h, s0, alpha_at, pieces[i])
        else:  # split the RK4 step on every knot inside
            s1, t = s0, t0
            while pieces[i].end_s < t1:
                knot, at = pieces[i].end_s, t - t0

                def shifted(dt: float, at: float = at) -> FloatOrArray:
                    return alpha_at(at + dt)

                s1 = self._rk4(t, knot - t, s1, shifted, pieces[i])
                t, i = knot, i + 1
            at = t - t0
            s1 = self._rk4(t, t1 - t, s1, lambda dt: alpha_at(at + dt), pieces[i])
        self._piece = i
        alpha1 = alpha_at(h)
        flying = ~st.landed
        down = flying & (np.asarray(s1[3]) < 0.0)
        if np.any(down):
            # Impact: linear in y between the samples (at 10 ms, within a few mm).
            x1, y1 = np.atleast_1d(s1[2]), np.atleast_1d(s1[3])
            frac = st.y[down] / (st.y[down] - y1[down])
            st.range_m[down] = st.x[down] + frac * (x1[down] - st.x[down])
            st.landing_time_s[down] = t0 + frac * h
            st.landed[down] = True
        keep = flying & ~down
        if self._one:
            if keep[0]:
                st.v[0], st.gamma[0], st.x[0], st.y[0] = s1
                st.alpha[0] = alpha1
        else:
            for name, row in zip(("v", "gamma", "x", "y"), s1, strict=True):
                getattr(st, name)[keep] = row[keep]
            st.alpha[keep] = alpha1[keep]
        st.t = t1
        return st

    @property
    def done(self) -> bool:
        return bool(np.all(self.state.landed))
