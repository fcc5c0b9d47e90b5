"""Discrete-time control elements stepped once per loop tick (step ``dt_s``, s), on plain floats.

Each element is a small mutable object: ``update(input) -> output`` once per tick, ``reset(output)``
to start from a given output in steady state (bumpless engagement: a mode that takes over a surface
starts its elements where the surface is). Continuous prototypes are discretised by:

* Tustin (bilinear, trapezoidal integration) for the PID's integrator and filtered derivative, the
  lead-lag, the washout and the second-order low-pass (a frequency response faithful up to a good
  fraction of the Nyquist frequency, no added delay);
* zero-order hold for the first-order low-pass (exact at the samples for a held input).

Signs and units are the caller's: an element neither knows nor changes them. Limits are in the output's
unit; rates in output unit per second.
"""

from __future__ import annotations

import itertools
import math
from bisect import bisect_right
from collections.abc import Mapping, Sequence


def _check_positive(name: str, value: float) -> None:
    if not (math.isfinite(value) and value > 0.0):
        raise ValueError(f"{name} must be a positive finite number, not {value!r}")


def _check_limits(low: float, high: float) -> None:
    if math.isnan(low) or math.isnan(high) or not low < high:
        raise ValueError(f"limits must satisfy low < high, got low {low!r}, high {high!r}")


def clamp(value: float, low: float, high: float) -> float:
    """``value`` limited to [low, high]."""
    return low if value < low else high if value > high else value


class Biquad:
    """A continuous transfer function of order ≤ 2, (n2 s² + n1 s + n0)/(d2 s² + d1 s + d0),
    discretised by Tustin at ``dt_s`` (direct form II transposed). ``prewarp_radps``: the frequency at
    which the discrete response matches the continuous one exactly (None: plain bilinear)."""

    def __init__(
        self,
        numerator: Sequence[float],
        denominator: Sequence[float],
        dt_s: float,
        prewarp_radps: float | None = None,
    ) -> None:
        _check_positive("dt_s", dt_s)
        if len(numerator) > 3 or len(denominator) > 3:
            raise ValueError("a biquad is at most second order: give up to 3 coefficients, s² first")
        n2, n1, n0 = (0.0,) * (3 - len(numerator)) + tuple(float(c) for c in numerator)
        d2, d1, d0 = (0.0,) * (3 - len(denominator)) + tuple(float(c) for c in denominator)
        if d2 == 0.0 and d1 == 0.0:
            raise ValueError("the denominator must have a root (d2 or d1 non-zero)")
        if n2 != 0.0 and d2 == 0.0:
            raise ValueError("improper transfer function: numerator of higher order than the denominator")
        k = 2.0 / dt_s
        if prewarp_radps is not None:
            _check_positive("prewarp_radps", prewarp_radps)
            k = prewarp_radps / math.tan(0.5 * prewarp_radps * dt_s)
        k2 = k * k
        a0 = d2 * k2 + d1 * k + d0
        self.b0 = (n2 * k2 + n1 * k + n0) / a0
        self.b1 = (2.0 * n0 - 2.0 * n2 * k2) / a0
        self.b2 = (n2 * k2 - n1 * k + n0) / a0
        self.a1 = (2.0 * d0 - 2.0 * d2 * k2) / a0
        self.a2 = (d2 * k2 - d1 * k + d0) / a0
        self.dc_gain = n0 / d0 if d0 != 0.0 else math.inf
        self.s1 = 0.0
        self.s2 = 0.0

    def update(self, u: float) -> float:
        """The output after this tick's input ``u``."""
        y = self.b0 * u + self.s1
        self.s1 = self.b1 * u - self.a1 * y + self.s2
        self.s2 = self.b2 * u - self.a2 * y
        return y

    def reset(self, output: float = 0.0, input_: float | None = None) -> None:
        """Steady state with a constant ``input_`` and ``output`` (default input: output / DC gain;
        give the input for a washout, whose steady output is 0 whatever the input)."""
        if input_ is None:
            input_ = 0.0 if output == 0.0 else output / self.dc_gain
        self.s2 = self.b2 * input_ - self.a2 * output
        self.s1 = self.b1 * input_ - self.a1 * output + self.s2


class LeadLag(Biquad):
    """k (τ_lead s + 1)/(τ_lag s + 1), Tustin. Phase lead when τ_lead > τ_lag."""

    def __init__(self, gain: float, tau_lead_s: float, tau_lag_s: float, dt_s: float) -> None:
        _check_positive("tau_lag_s", tau_lag_s)
        if not (math.isfinite(tau_lead_s) and tau_lead_s >= 0.0):
            raise ValueError(f"tau_lead_s must be a non-negative finite number, not {tau_lead_s!r}")
        super().__init__((gain * tau_lead_s, gain), (tau_lag_s, 1.0), dt_s)


class Washout(Biquad):
    """τ s/(τ s + 1), Tustin: passes changes, removes the steady part of the input (time constant τ, s)."""

    def __init__(self, tau_s: float, dt_s: float) -> None:
        _check_positive("tau_s", tau_s)
        super().__init__((tau_s, 0.0), (tau_s, 1.0), dt_s)

    def reset(self, output: float = 0.0, input_: float | None = None) -> None:
        """Steady state with a constant ``input_`` (the washout's steady output is 0)."""
        super().reset(0.0, output if input_ is None else input_)


class SecondOrderLowPass(Biquad):
    """ωn²/(s² + 2ζωn s + ωn²), Tustin prewarped at ωn (so the discrete filter peaks where it should)."""

    def __init__(self, natural_frequency_radps: float, damping: float, dt_s: float) -> None:
        _check_positive("natural_frequency_radps", natural_frequency_radps)
        _check_positive("damping", damping)
        wn = natural_frequency_radps
        super().__init__((wn * wn,), (1.0, 2.0 * damping * wn, wn * wn), dt_s, prewarp_radps=wn)


class FirstOrderLowPass:
    """1/(τ s + 1) by zero-order hold: y ← a y + (1 − a) u, a = exp(−dt/τ) (exact for a held input)."""

    def __init__(self, tau_s: float, dt_s: float) -> None:
        _check_positive("tau_s", tau_s)
        _check_positive("dt_s", dt_s)
        self.a = math.exp(-dt_s / tau_s)
        self.y = 0.0

    def update(self, u: float) -> float:
        """The output at the end of a tick over which the input is held at ``u``."""
        self.y = self.a * self.y + (1.0 - self.a) * u
        return self.y

    def reset(self, output: float = 0.0) -> None:
        """Start at ``output`` in steady state."""
        self.y = output


class RateLimiter:
    """The input followed at no more than ``rate_max`` (output unit per s) per tick."""

    def __init__(self, rate_max: float, dt_s: float) -> None:
        _check_positive("rate_max", rate_max)
        _check_positive("dt_s", dt_s)
        self.step_max = rate_max * dt_s
        self.y = 0.0

    def update(self, u: float) -> float:
        """The output moved towards ``u`` by at most ``rate_max * dt``."""
        self.y += clamp(u - self.y, -self.step_max, self.step_max)
        return self.y

    def reset(self, output: float = 0.0) -> None:
        """Start at ``output``."""
        self.y = output


class PositionLimiter:
    """The input limited to [low, high] (stateless; ``limited`` says whether the last input was cut)."""

    def __init__(self, low: float, high: float) -> None:
        _check_limits(low, high)
        self.low = low
        self.high = high
        self.limited = False

    def update(self, u: float) -> float:
        """``u`` limited to [low, high]."""
        y = clamp(u, self.low, self.high)
        self.limited = y != u
        return y

    def reset(self, output: float = 0.0) -> None:
        """Nothing to remember (kept for the common element interface)."""
        self.limited = False


class PID:
    """u = kp e + ki ∫e dt + kd ė_f, with ė_f the derivative filtered by 1/(τ_d s + 1), limited to
    [out_min, out_max] with anti-windup.

    Tustin for the integral and the filtered derivative. The integrator holds the integral *term*
    (ki ∫e), so a gain change (a gain schedule) does not bump the output. Anti-windup:
    ``"clamp"`` stops integrating while the output is limited and the error would drive it further;
    ``"back_calculation"`` feeds the limiter's cut back into the integrator with gain ``kt`` (1/s;
    default √(ki/kd) or ki/kp, Åström & Hägglund's rule of thumb).
    """

    def __init__(
        self,
        kp: float,
        ki: float,
        kd: float,
        dt_s: float,
        tau_d_s: float | None = None,
        out_min: float = -math.inf,
        out_max: float = math.inf,
        anti_windup: str = "clamp",
        kt: float | None = None,
    ) -> None:
        _check_positive("dt_s", dt_s)
        _check_limits(out_min, out_max)
        if anti_windup not in ("clamp", "back_calculation"):
            raise ValueError(f"anti_windup must be 'clamp' or 'back_calculation', not {anti_windup!r}")
        self.dt_s = dt_s
        self.kp, self.ki, self.kd = kp, ki, kd
        self.tau_d_s = tau_d_s if tau_d_s is not None else 10.0 * dt_s
        _check_positive("tau_d_s", self.tau_d_s)
        self.out_min, self.out_max = out_min, out_max
        self.anti_windup = anti_windup
        if kt is None:
            kt = math.sqrt(ki / kd) if kd > 0.0 and ki > 0.0 else (ki / kp if kp > 0.0 else 1.0 / dt_s)
        self.kt = kt
        self.integral = 0.0
        self.derivative = 0.0
        self.last_error = 0.0
        self.last_proportional = 0.0
        self.limited = False

    def set_gains(self, kp: float, ki: float, kd: float) -> None:
        """New gains from the next update on (the integral term is kept: no bump)."""
        self.kp, self.ki, self.kd = kp, ki, kd

    def update(self, error: float, proportional_error: float | None = None) -> float:
        """The limited output for this tick's ``error``. ``proportional_error``: what the proportional
        and derivative terms act on instead (setpoint weighting, e.g. ``y − b r`` with the integral on
        ``y − r``: the same loop gain, less overshoot to a command), default ``error``."""
        pe = error if proportional_error is None else proportional_error
        dt = self.dt_s
        c = 2.0 * self.tau_d_s
        # filtered derivative s/(τ s + 1), Tustin: d_k = ((c − dt) d_{k−1} + 2 (e_k − e_{k−1}))/(c + dt)
        self.derivative = ((c - dt) * self.derivative + 2.0 * (pe - self.last_proportional)) / (c + dt)
        self.last_proportional = pe
        increment = 0.5 * self.ki * dt * (error + self.last_error)
        self.last_error = error
        unlimited = self.kp * pe + self.kd * self.derivative + self.integral + increment
        output = clamp(unlimited, self.out_min, self.out_max)
        self.limited = output != unlimited
        if self.anti_windup == "clamp":
            if not (self.limited and (unlimited - output) * increment > 0.0):
                self.integral += increment
        else:
            self.integral += increment + self.kt * dt * (output - unlimited)
        return output

    def reset(self, output: float = 0.0, error: float = 0.0, proportional_error: float | None = None) -> None:
        """Start so that this ``error`` (and ``proportional_error``, default ``error``) gives ``output``
        (the integral term takes the difference)."""
        pe = error if proportional_error is None else proportional_error
        self.last_error = error
        self.last_proportional = pe
        self.derivative = 0.0
        self.integral = clamp(output, self.out_min, self.out_max) - self.kp * pe
        self.limited = False


class GainSchedule:
    """Gains tabulated over one scheduling variable (dynamic pressure, Pa, or Mach), interpolated
    linearly between breakpoints and held at the end values outside them."""

    def __init__(
        self, variable: str, breakpoints: Sequence[float], gains: Mapping[str, Sequence[float]]
    ) -> None:
        if variable not in ("qbar_pa", "mach"):
            raise ValueError(f"a gain schedule runs over 'qbar_pa' or 'mach', not {variable!r}")
        points = [float(b) for b in breakpoints]
        if not points or any(not math.isfinite(b) for b in points):
            raise ValueError("a gain schedule needs at least one finite breakpoint")
        if any(b >= c for b, c in itertools.pairwise(points)):
            raise ValueError(f"breakpoints must increase strictly, got {points}")
        for name, values in gains.items():
            if len(values) != len(points):
                raise ValueError(f"gain {name!r} has {len(values)} values for {len(points)} breakpoints")
        self.variable = variable
        self.breakpoints = tuple(points)
        self.table = {name: tuple(float(v) for v in values) for name, values in gains.items()}

    def __call__(self, x: float) -> dict[str, float]:
        """Every gain at ``x`` (the scheduling variable's value)."""
        points = self.breakpoints
        if len(points) == 1 or x <= points[0]:
            return {name: values[0] for name, values in self.table.items()}
        if x >= points[-1]:
            return {name: values[-1] for name, values in self.table.items()}
        i = bisect_right(points, x) - 1
        w = (x - points[i]) / (points[i + 1] - points[i])
        return {name: values[i] + w * (values[i + 1] - values[i]) for name, values in self.table.items()}
