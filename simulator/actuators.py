"""Control-surface actuators: position and rate limits with zeroth-, first- or second-order dynamics.

An :class:`Actuator` is immutable data; its state is ``order`` floats kept in the airframe state
(order 0: none, the surface follows the clamped command at once; order 1: the position δ; order 2:
δ and its rate δ̇). Commands are clamped to ±``max_rad`` first. Dynamics (SI, rad, s)::

    order 1:  δ̇ = clamp((δc − δ)/τ, ±rate_max)
    order 2:  δ̈ = ωn² (δc − δ) − 2 ζ ωn δ̇,  and δ̈ is cut to 0 where it would push δ̇ beyond ±rate_max
              or δ beyond ±max_rad (δ̇ is then also held at 0 there)
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Actuator:
    """One surface actuator (rad, rad/s, s)."""

    max_rad: float
    rate_max_radps: float = math.inf
    order: int = 0
    time_constant_s: float = 0.0
    natural_frequency_radps: float = 0.0
    damping_nd: float = 0.0

    def __post_init__(self) -> None:
        if self.order not in (0, 1, 2):
            raise ValueError(f"actuator order must be 0, 1 or 2, got {self.order!r}")
        if not self.max_rad > 0.0 or not self.rate_max_radps > 0.0:
            raise ValueError("actuator max_rad and rate_max_radps must be positive")
        if self.order == 1 and not self.time_constant_s > 0.0:
            raise ValueError("a first-order actuator needs time_constant_s > 0")
        if self.order == 2 and not (self.natural_frequency_radps > 0.0 and self.damping_nd > 0.0):
            raise ValueError("a second-order actuator needs natural_frequency_radps > 0 and damping_nd > 0")

    def clamp(self, command_rad: float) -> float:
        """The command limited to ±max_rad."""
        m = self.max_rad
        return m if command_rad > m else (-m if command_rad < -m else command_rad)

    def equilibrium(self, command_rad: float) -> tuple[float, ...]:
        """The actuator state at rest on ``command_rad`` (clamped)."""
        position = self.clamp(command_rad)
        return ((), (position,), (position, 0.0))[self.order]

    def position(self, state: tuple[float, ...], command_rad: float) -> float:
        """Surface position, rad: the clamped command (order 0) or the first state."""
        return self.clamp(command_rad) if self.order == 0 else state[0]

    def rates(self, state: tuple[float, ...], command_rad: float) -> tuple[float, ...]:
        """Time derivative of the actuator state under ``command_rad``."""
        order = self.order
        if order == 0:
            return ()
        m = self.max_rad
        command = m if command_rad > m else (-m if command_rad < -m else command_rad)  # self.clamp, inline
        limit = self.rate_max_radps
        if order == 1:
            rate = (command - state[0]) / self.time_constant_s
            return (limit if rate > limit else (-limit if rate < -limit else rate),)
        position, rate = state
        wn = self.natural_frequency_radps
        accel = wn * wn * (command - position) - 2.0 * self.damping_nd * wn * rate
        if (rate >= limit and accel > 0.0) or (rate <= -limit and accel < 0.0):
            accel = 0.0
        if (position >= self.max_rad and rate > 0.0) or (position <= -self.max_rad and rate < 0.0):
            return (0.0, min(accel, 0.0) if rate > 0.0 else max(accel, 0.0))
        return (rate, accel)
