"""Fly a control law on the nonlinear airframe without the bus: the loop's order, in one function.

Each tick, as the sim node does it: the State message of the airframe state (air data relative to the
air), the law's controls for it, then one RK4 step of the airframe under those controls in the tick's
air motion (mean wind + turbulence, held over the step). Used by the laws' tests and benchmarks to
check a law against the aircraft it was designed for.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from simulator import airframe
from simulator.aircraft import AircraftModel
from simulator.autopilot.law import ControlLaw
from simulator.messages import AutopilotRequest, Controls, State
from simulator.turbulence import Turbulence, TurbulenceConfig

Event = Callable[[int, State, ControlLaw], None]
"""Called before the law's update at every tick: (tick, state, law); it may ``law.request(...)``."""

FT_M = 0.3048
KT_MPS = 1852.0 / 3600.0


@dataclass
class StepChecks:
    """Issue 5's step checks as an :data:`Event`: at tick 0 engage ``altitude_hold``, ``heading_hold``
    and ``cas_hold`` at the present values (kept in ``targets``, SI), then +100 ft at ``altitude_at_s``,
    a heading of 15° at ``heading_at_s`` and −5 kt at ``cas_at_s`` (s); ticks of ``dt_s``."""

    dt_s: float
    altitude_at_s: float
    heading_at_s: float
    cas_at_s: float
    targets: dict[str, float] = field(default_factory=dict)

    def __call__(self, tick: int, state: State, law: ControlLaw) -> None:
        if tick == 0:
            law.request(AutopilotRequest(engage=("altitude_hold", "heading_hold", "cas_hold")), state)
            self.targets.update(law.targets())
        elif tick == round(self.altitude_at_s / self.dt_s):
            law.request(
                AutopilotRequest(targets={"altitude_m": self.targets["altitude_m"] + 100.0 * FT_M}), state
            )
        elif tick == round(self.heading_at_s / self.dt_s):
            law.request(AutopilotRequest(targets={"heading_rad": math.radians(15.0)}), state)
        elif tick == round(self.cas_at_s / self.dt_s):
            law.request(AutopilotRequest(targets={"cas_mps": self.targets["cas_mps"] - 5.0 * KT_MPS}), state)


@dataclass(frozen=True)
class Flight:
    """The sampled flight (one row per tick, before the tick's step), SI.

    ``euler_rad`` (φ, θ, ψ), ``omega_radps`` (p, q, r body), ``air_rad`` (α, β, γ), ``tas_mps``,
    ``h_m``, ``controls`` (δe, δa, δr rad, throttle: what the law sent), ``states`` (the airframe
    state tuples).
    """

    t_s: np.ndarray
    euler_rad: np.ndarray
    omega_radps: np.ndarray
    air_rad: np.ndarray
    tas_mps: np.ndarray
    h_m: np.ndarray
    controls: np.ndarray
    states: list[tuple[float, ...]]


def fly(
    model: AircraftModel,
    x0: tuple[float, ...],
    law: ControlLaw,
    pilot: Controls | Callable[[float], Controls],
    dt_s: float,
    duration_s: float,
    event: Event | None = None,
    turbulence: str | None = None,
    seed: int = 0,
) -> Flight:
    """Fly ``law`` from airframe state ``x0`` for ``duration_s`` at step ``dt_s`` with the pilot's
    controls ``pilot`` (fixed, e.g. the trim: hands off; or a function of sim time, s), in still air
    or in MIL-F-8785C Dryden turbulence of ``turbulence`` severity ("light", "moderate", "severe")
    seeded by ``seed``.

    Raises ValueError if the airframe state stops being finite (the law diverged).
    """
    from simulator.sim_node import state_message  # lazily: the sim node imports the bus

    n = round(duration_s / dt_s)
    dt_ns = round(dt_s * 1e9)
    gusts = None
    if turbulence is not None:
        config = TurbulenceConfig(airframe.wingspan_m(model), dt_s, severity=turbulence)  # type: ignore[arg-type]
        gusts = Turbulence(config, seed)
    x = x0
    rows = []
    states = []
    pilot_at = pilot if callable(pilot) else (lambda _t: pilot)
    controls = pilot_at(0.0)
    for tick in range(n):
        air = None
        if gusts is not None:
            tas = math.sqrt(x[3] * x[3] + x[4] * x[4] + x[5] * x[5])
            air = airframe.AirMotion.from_gust((0.0, 0.0, 0.0), gusts.step(-x[2], tas))
        state = state_message(model, x, controls, tick, dt_ns, air)
        if event is not None:
            event(tick, state, law)
        controls = law.update(state, pilot_at(tick * dt_s))
        v_down = state.v_ned_mps[2]
        gamma = math.asin(max(-1.0, min(1.0, -v_down / max(math.hypot(*state.v_ned_mps), 1e-9))))
        rows.append(
            (tick * dt_s, *state.euler_rad, *state.omega_body_radps, state.alpha_rad, state.beta_rad, gamma,
             state.tas_mps, state.h_msl_m, controls.elevator_rad, controls.aileron_rad, controls.rudder_rad,
             controls.throttle)
        )  # fmt: skip
        states.append(x)
        x = airframe.step(model, x, controls, dt_s, air)
        if not airframe.is_finite(x):
            raise ValueError(f"the airframe diverged at t = {tick * dt_s:.3f} s under law {law.name!r}")
    a = np.array(rows)
    return Flight(a[:, 0], a[:, 1:4], a[:, 4:7], a[:, 7:10], a[:, 10], a[:, 11], a[:, 12:16], states)
