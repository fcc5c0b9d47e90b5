"""Controlled elements of a tracking task: K, K/s, K/s² or any SISO LTI system, at the loop rate.

An element is immutable (its continuous model, its zero-order-hold discretisation and the number of
free integrators near crossover that the pilot models adapt to); its state is a small array. The output
is sampled before the new input is applied: y[k] = C x[k] + D u[k-1], so an element with direct
feedthrough (a pure gain) passes its input on one sample later (10 ms at 100 Hz); elements without
feedthrough are exact at the sample instants.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy import signal

from pilot_models.lti import (
    DiscreteLTI,
    as_state_space,
    continuous_response,
    discretise,
    dominant_realisation,
)

RESPONSE_GRIDS_KEPT = 8
"""Frequency grids whose responses a ControlledElement keeps (the oldest dropped first)."""
DOMINANT_GRID_RAD_S = np.logspace(-3, 2.5, 400)
"""Angular frequencies (rad/s) on which an element's dominant realisation judges its modes' shares: the
pilot models' loops, and down to a period of 100 minutes (an airframe's height mode)."""


@dataclass(frozen=True)
class ControlledElement:
    """A controlled element: continuous model, its discretisation at ``dt_s``, and a name."""

    name: str
    continuous: signal.StateSpace
    discrete: DiscreteLTI
    integrators: int
    """Free integrators of the element near crossover (0 for K, 1 for K/s, 2 for K/s²)."""
    _responses: dict = field(default_factory=dict, init=False, repr=False, compare=False)
    """``frequency_response``'s results by frequency grid (derived data, not part of the value)."""
    _dominant: list = field(default_factory=list, init=False, repr=False, compare=False)
    """``dominant``, once computed (derived data)."""

    @property
    def dt_s(self) -> float:
        """Loop time step (s)."""
        return self.discrete.dt_s

    def initial_state(self) -> np.ndarray:
        """Element state [x..., last input] at rest."""
        return np.zeros(self.discrete.order + 1)

    def output(self, state: np.ndarray) -> float:
        """y[k] = C x[k] + D u[k-1]."""
        return self.discrete.output(state[:-1], float(state[-1]))

    def step(self, state: np.ndarray, u: float) -> np.ndarray:
        """The state after holding the input ``u`` for one time step (a new array)."""
        return np.append(self.discrete.advance(state[:-1], u), u)

    @property
    def dominant(self) -> signal.StateSpace:
        """The continuous model without the modes its transfer function barely carries, on
        :data:`DOMINANT_GRID_RAD_S` (:func:`pilot_models.lti.dominant_realisation`; computed once): what
        the pilot models count poles on and the optimal-control model takes as its internal model."""
        if not self._dominant:
            self._dominant.append(dominant_realisation(self.continuous, DOMINANT_GRID_RAD_S))
        return self._dominant[0]

    def frequency_response(self, omega_rad_s: np.ndarray) -> np.ndarray:
        """Hc(jω) of the continuous element (a new array), kept for the last few frequency grids: the
        pilot models' designs evaluate an element on the same grids many times over."""
        w = np.asarray(omega_rad_s, dtype=float)
        key = (w.shape, w.tobytes())
        response = self._responses.get(key)
        if response is None:
            response = continuous_response(self.continuous, w)
            if len(self._responses) >= RESPONSE_GRIDS_KEPT:
                self._responses.pop(next(iter(self._responses)))
            self._responses[key] = response
        return response.copy()


CROSSOVER_BAND_RAD_S = (2.0, 5.0)
"""The band whose gain slope classifies an element (the crossover rules' ωc lie in it)."""


def gain_slope(system: signal.StateSpace, band_rad_s: tuple[float, float] = CROSSOVER_BAND_RAD_S) -> float:
    """The slope of |H| over ``band_rad_s`` in units of −20 dB/decade (1 for K/s, 2 for K/s²)."""
    h = np.abs(continuous_response(system, np.asarray(band_rad_s)))
    return float(-np.log10(h[1] / h[0]) / np.log10(band_rad_s[1] / band_rad_s[0]))


def integrators_near_crossover(
    system: signal.StateSpace, band_rad_s: tuple[float, float] = CROSSOVER_BAND_RAD_S
) -> int:
    """Number of free integrators the element looks like in the crossover band: :func:`gain_slope`
    rounded and clipped to 0..2 (the cases the crossover rules cover)."""
    return int(np.clip(round(gain_slope(system, band_rad_s)), 0, 2))


def from_lti(
    system: signal.lti | signal.StateSpace | tuple, dt_s: float, name: str = "element"
) -> ControlledElement:
    """A controlled element from any continuous SISO system (``lti``, ``(num, den)`` or ``(A, B, C, D)``)."""
    ss = as_state_space(system)
    return ControlledElement(name, ss, discretise(ss, dt_s), integrators_near_crossover(ss))


def gain(k: float, dt_s: float) -> ControlledElement:
    """Yc = K."""
    return from_lti(([k], [1.0]), dt_s, f"{k:g}")


def integrator(k: float, dt_s: float) -> ControlledElement:
    """Yc = K/s."""
    return from_lti(([k], [1.0, 0.0]), dt_s, f"{k:g}/s")


def double_integrator(k: float, dt_s: float) -> ControlledElement:
    """Yc = K/s²."""
    return from_lti(([k], [1.0, 0.0, 0.0]), dt_s, f"{k:g}/s^2")
