"""Sum-of-sines forcing functions for tracking tasks (TU Delft practice, see the package README).

Each sine sits at an integer multiple n of the base frequency ω0 = 2π/T of the measurement time T, so
every one completes whole periods in T and a discrete Fourier transform of exactly T seconds finds it in
a single bin without leakage. Amplitudes follow the shaping filter |(1+0.1jω)²/(1+0.8jω)²| (the
magnitudes at the chosen frequencies, then scaled to the requested standard deviation). Phases are drawn
from a seeded generator: of ``phase_trials`` random phase sets the one with the lowest crest factor
(peak / rms over the measurement time) is kept, so the same seed always gives the same signal.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

MEASUREMENT_TIME_S = 81.92
"""Measurement time T (s): 8192 samples at 100 Hz."""

DISTURBANCE_MULTIPLES = (5, 11, 23, 37, 51, 71, 101, 137, 171, 226)
"""Integer multiples of ω0 for the disturbance forcing (REFERENCES.md, TU Delft)."""

TARGET_MULTIPLES = (6, 13, 27, 41, 53, 73, 103, 139, 194, 229)
"""Integer multiples of ω0 for the target forcing (REFERENCES.md, TU Delft)."""


SHAPING_FILTER: tuple[tuple[float, ...], tuple[float, ...]] = ((0.01, 0.2, 1.0), (0.64, 1.6, 1.0))
"""(1+0.1s)²/(1+0.8s)²: numerator and denominator coefficients in s, highest power first."""


def shaping_gain(omega_rad_s: np.ndarray) -> np.ndarray:
    """|(1+0.1jω)²/(1+0.8jω)²|, the amplitude shaping of the forcing functions (``SHAPING_FILTER``)."""
    jw = 1j * np.asarray(omega_rad_s, dtype=float)
    num, den = SHAPING_FILTER
    return np.abs(np.polyval(num, jw) / np.polyval(den, jw))


@dataclass(frozen=True)
class SumOfSines:
    """f(t) = Σ a_i sin(ω_i t + φ_i), ω_i = n_i · 2π/T."""

    multiples: tuple[int, ...]
    amplitudes: np.ndarray
    phases_rad: np.ndarray
    measurement_time_s: float

    @property
    def omega_rad_s(self) -> np.ndarray:
        """The sine frequencies ω_i (rad/s)."""
        return np.asarray(self.multiples, dtype=float) * (2 * np.pi / self.measurement_time_s)

    def __call__(self, t_s: np.ndarray | float) -> np.ndarray:
        """The signal at the times ``t_s`` (s)."""
        t = np.asarray(t_s, dtype=float)
        return np.sin(np.multiply.outer(t, self.omega_rad_s) + self.phases_rad) @ self.amplitudes

    def crest_factor(self, samples: int = 4096) -> float:
        """Peak |f| over rms of f, sampled over one measurement time."""
        x = self(np.arange(samples) * (self.measurement_time_s / samples))
        return float(np.max(np.abs(x)) / np.sqrt(np.mean(x**2)))


def sum_of_sines(
    multiples: tuple[int, ...],
    seed: int,
    std: float = 1.0,
    measurement_time_s: float = MEASUREMENT_TIME_S,
    phase_trials: int = 200,
) -> SumOfSines:
    """A shaped sum of sines at ``multiples`` of 2π/T, standard deviation ``std``, phases from ``seed``.

    Raises ValueError for repeated or non-positive multiples, a non-positive time or trial count.
    """
    ns = tuple(int(n) for n in multiples)
    if not ns or len(set(ns)) != len(ns) or min(ns) < 1 or ns != tuple(multiples):
        raise ValueError(f"multiples must be distinct positive integers, got {multiples}")
    if not measurement_time_s > 0 or phase_trials < 1 or not std >= 0:
        raise ValueError("measurement time, std and phase_trials must be positive")
    omega = np.asarray(ns, dtype=float) * (2 * np.pi / measurement_time_s)
    shape = shaping_gain(omega)
    amplitudes = shape * (std / np.sqrt(np.sum(shape**2) / 2))
    rng = np.random.default_rng(seed)
    candidates = rng.uniform(0, 2 * np.pi, size=(phase_trials, len(ns)))
    best = min(
        (SumOfSines(ns, amplitudes, phases, measurement_time_s) for phases in candidates),
        key=SumOfSines.crest_factor,
    )
    return best


def disturbance_forcing(seed: int, std: float = 1.0, **kwargs) -> SumOfSines:
    """The standard disturbance forcing (DISTURBANCE_MULTIPLES over 81.92 s unless given otherwise)."""
    return sum_of_sines(kwargs.pop("multiples", DISTURBANCE_MULTIPLES), seed, std, **kwargs)


def target_forcing(seed: int, std: float = 1.0, **kwargs) -> SumOfSines:
    """The standard target forcing (TARGET_MULTIPLES over 81.92 s unless given otherwise)."""
    return sum_of_sines(kwargs.pop("multiples", TARGET_MULTIPLES), seed, std, **kwargs)
