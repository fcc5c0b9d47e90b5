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

from simulator.codegen import compile_function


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
        """Time derivative of the actuator state under ``command_rad`` (:meth:`rates_source`)."""
        compiled = self.__dict__.get("_rates")
        if compiled is None:
            unpack = ((), ("s0 = state[0]",), ("s0, s1 = state",))[self.order]
            lines, namespace, outputs = self.rates_source("a", ("s0", "s1")[: self.order], "c")
            body = (*unpack, *lines, f"return ({''.join(f'{name}, ' for name in outputs)})")
            compiled = compile_function(
                "rates", ["def rates(state, c):", *(f"    {x}" for x in body)], namespace
            )
            object.__setattr__(self, "_rates", compiled)  # derived, not part of the actuator's value
        return compiled(state, command_rad)

    def rates_source(
        self, name: str, state: tuple[str, ...], command: str
    ) -> tuple[list[str], dict[str, float], tuple[str, ...]]:
        """The rates as generated code: source lines computing them from the locals named ``state``
        (the actuator's ``order`` state values) and ``command`` (the command, rad), the globals they
        read (named after ``name``) and the names of the rates they leave. The one copy of the
        dynamics (see the module docstring), behind :meth:`rates` and the aircraft's generated rates."""
        n = name
        namespace = {
            f"{n}_max": self.max_rad,
            f"{n}_limit": self.rate_max_radps,
            f"{n}_tau": self.time_constant_s,
            f"{n}_wn": self.natural_frequency_radps,
            f"{n}_zeta": self.damping_nd,
        }
        if self.order == 0:
            return [], namespace, ()
        # the command clamped to ±max_rad (self.clamp, inline)
        lines = [
            f"{n}_c = {n}_max if {command} > {n}_max else (-{n}_max if {command} < -{n}_max else {command})"
        ]
        if self.order == 1:
            lines += [
                f"{n}_rate = ({n}_c - {state[0]}) / {n}_tau",
                f"{n}_rate = {n}_limit if {n}_rate > {n}_limit"
                f" else (-{n}_limit if {n}_rate < -{n}_limit else {n}_rate)",
            ]
            return lines, namespace, (f"{n}_rate",)
        position, rate = state
        lines += [
            f"{n}_accel = {n}_wn * {n}_wn * ({n}_c - {position}) - 2.0 * {n}_zeta * {n}_wn * {rate}",
            f"if ({rate} >= {n}_limit and {n}_accel > 0.0) or ({rate} <= -{n}_limit and {n}_accel < 0.0):",
            f"    {n}_accel = 0.0",
            f"if ({position} >= {n}_max and {rate} > 0.0) or ({position} <= -{n}_max and {rate} < 0.0):",
            f"    {n}_d0 = 0.0",
            f"    {n}_d1 = min({n}_accel, 0.0) if {rate} > 0.0 else max({n}_accel, 0.0)",
            "else:",
            f"    {n}_d0, {n}_d1 = {rate}, {n}_accel",
        ]
        return lines, namespace, (f"{n}_d0", f"{n}_d1")
