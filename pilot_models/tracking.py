"""Tracking tasks: target and disturbance forcing, a pilot model, a controlled element.

The loop at time step dt: in a compensatory task the display shows only e[k] = ft[k] − y[k]; in a
pursuit task it shows the target ft[k] and the output y[k] apart (the error is their difference); the
pilot returns u[k]; the element gets u[k] + fd[k] (the disturbance enters at the element input),
optionally through an actuator rate limit. A run lasts ``run_in_s`` + the forcing's measurement time T;
the histories returned are the last T seconds (an exact number of samples, so the forcing frequencies
fall on Fourier bins).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from pilot_models.elements import ControlledElement
from pilot_models.forcing import SumOfSines


class Pilot(Protocol):
    """What a tracking task needs of a pilot model."""

    def initial_state(self, dt_s: float, seed: int = 0) -> Any: ...

    def step(self, state: Any, displayed_error: float, dt_s: float) -> float: ...


class PursuitPilot(Protocol):
    """What a pursuit tracking task needs of a pilot model: target and output seen apart."""

    def initial_state(self, dt_s: float, seed: int = 0) -> Any: ...

    def step(self, state: Any, target: float, output: float, dt_s: float) -> float: ...


@dataclass(frozen=True)
class TrackingRun:
    """Time histories of the measurement window (arrays of equal length, sample k at ``t_s[k]``)."""

    dt_s: float
    t_s: np.ndarray
    target: np.ndarray
    disturbance: np.ndarray
    error: np.ndarray
    control: np.ndarray
    """Pilot output u."""
    element_input: np.ndarray
    """What the element received: u + fd, after the rate limit if any."""
    output: np.ndarray
    rate_limited: np.ndarray
    """True where the actuator rate limit was active."""


def _samples(duration_s: float, dt_s: float, what: str) -> int:
    n = round(duration_s / dt_s)
    if n < 1 or abs(n * dt_s - duration_s) > 1e-9 * max(1.0, duration_s):
        raise ValueError(f"{what} {duration_s} s is not a whole number of time steps of {dt_s} s")
    return n


def run_compensatory(
    pilot: Pilot,
    element: ControlledElement,
    target: SumOfSines | None = None,
    disturbance: SumOfSines | None = None,
    seed: int = 0,
    run_in_s: float = 5.0,
    rate_limit_per_s: float | None = None,
) -> TrackingRun:
    """Fly a compensatory tracking task with ``pilot`` on ``element`` at the element's time step."""
    state = pilot.initial_state(element.dt_s, seed)
    return _fly(lambda ft, y, dt: pilot.step(state, ft - y, dt), element, target, disturbance, run_in_s,
                rate_limit_per_s)  # fmt: skip


def run_pursuit(
    pilot: PursuitPilot,
    element: ControlledElement,
    target: SumOfSines,
    disturbance: SumOfSines | None = None,
    seed: int = 0,
    run_in_s: float = 5.0,
    rate_limit_per_s: float | None = None,
) -> TrackingRun:
    """Fly a pursuit tracking task (target and output displayed apart) with ``pilot`` on ``element``."""
    if target is None:
        raise ValueError("a pursuit task needs a target forcing function (without one it is compensatory)")
    state = pilot.initial_state(element.dt_s, seed)
    return _fly(lambda ft, y, dt: pilot.step(state, ft, y, dt), element, target, disturbance, run_in_s,
                rate_limit_per_s)  # fmt: skip


def _fly(
    pilot_step: Callable[[float, float, float], float],
    element: ControlledElement,
    target: SumOfSines | None,
    disturbance: SumOfSines | None,
    run_in_s: float,
    rate_limit_per_s: float | None,
) -> TrackingRun:
    """The tracking loop; ``pilot_step(target, output, dt)`` is the pilot with its state bound."""
    forcings = [f for f in (target, disturbance) if f is not None]
    if not forcings:
        raise ValueError("a tracking run needs a target or a disturbance forcing function")
    if len({f.measurement_time_s for f in forcings}) > 1:
        raise ValueError("target and disturbance forcing must share one measurement time")
    dt = element.dt_s
    n_meas = _samples(forcings[0].measurement_time_s, dt, "measurement time")
    n_run_in = _samples(run_in_s, dt, "run-in") if run_in_s else 0
    n = n_run_in + n_meas
    t = (np.arange(n) - n_run_in) * dt
    ft = target(t) if target is not None else np.zeros(n)
    fd = disturbance(t) if disturbance is not None else np.zeros(n)
    e, u, ut, y = (np.empty(n) for _ in range(4))
    limited = np.zeros(n, dtype=bool)
    max_change = np.inf if rate_limit_per_s is None else rate_limit_per_s * dt
    el_state = element.initial_state()
    previous = 0.0
    for k in range(n):
        y[k] = element.output(el_state)
        e[k] = ft[k] - y[k]
        u[k] = pilot_step(ft[k], y[k], dt)
        wanted = u[k] + fd[k]
        ut[k] = previous + np.clip(wanted - previous, -max_change, max_change)
        limited[k] = ut[k] != wanted
        previous = ut[k]
        el_state = element.step(el_state, ut[k])
    keep = slice(n_run_in, n)
    return TrackingRun(dt, t[keep], ft[keep], fd[keep], e[keep], u[keep], ut[keep], y[keep], limited[keep])
