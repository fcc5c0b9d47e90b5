"""Sum-of-sines forcing functions for tracking tasks (TU Delft practice, see the package README).

Each sine sits at an integer multiple n of the base frequency ω0 = 2π/T of the measurement time T, so
every one completes whole periods in T and a discrete Fourier transform of exactly T seconds finds it in
a single bin without leakage. Amplitudes follow the shaping filter |(1+0.1jω)²/(1+0.8jω)²| (the
magnitudes at the chosen frequencies, then scaled to the requested standard deviation). Phases are drawn
from a seeded generator: of ``phase_trials`` random phase sets the one with the lowest crest factor
(peak / rms over the measurement time) is kept, so the same seed always gives the same signal.

McRuer's experiments, where the crossover law's figures come from, used random-appearing forcing of a
rectangular spectrum instead [recalled]: ``rectangular_forcing`` (equal amplitudes up to a bandwidth ωi,
a low shelf above it), and ``rectangular_forcing_model`` for the spectrum a pilot model learns of it.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy import signal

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
class Lines:
    """A forcing's sines as a pilot model weighs them: angular frequencies ω_i (rad/s) and amplitudes a_i
    (the forcing's units), phases left out; any frequencies (a script's sum of sines need not be whole
    multiples of one period)."""

    omega_rad_s: np.ndarray
    amplitudes: np.ndarray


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
    shape: Callable[[np.ndarray], np.ndarray] = shaping_gain,
) -> SumOfSines:
    """A shaped sum of sines at ``multiples`` of 2π/T, standard deviation ``std``, phases from ``seed``;
    the amplitudes in proportion to ``shape`` at the sine frequencies (rad/s), by default
    ``shaping_gain``.

    Raises ValueError for repeated or non-positive multiples, a non-positive time or trial count.
    """
    ns = tuple(int(n) for n in multiples)
    if not ns or len(set(ns)) != len(ns) or min(ns) < 1 or ns != tuple(multiples):
        raise ValueError(f"multiples must be distinct positive integers, got {multiples}")
    if not measurement_time_s > 0 or phase_trials < 1 or not std >= 0:
        raise ValueError("measurement time, std and phase_trials must be positive")
    omega = np.asarray(ns, dtype=float) * (2 * np.pi / measurement_time_s)
    shape = np.asarray(shape(omega), dtype=float)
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


MCRUER_BANDWIDTH_RAD_S = 2.5
"""Bandwidth ωi (rad/s) of McRuer's rectangular forcing by default: the middle of the 1.5–4 rad/s of
McRuer et al. 1965 and McRuer & Jex 1967 [recalled], the range the crossover law's figures were measured
over."""

SHELF_RATIO = 0.1
"""Amplitude of the shelf above ωi relative to the main band (a tenth, −20 dB [recalled]: McRuer's
forcing carried a low-amplitude high-frequency shelf so the describing function could be measured
above ωi)."""

SHELF_TOP_RAD_S = 15.0
"""Highest shelf frequency (rad/s), well above any crossover of the law."""


def rectangular_gain(
    omega_rad_s: np.ndarray, bandwidth_rad_s: float = MCRUER_BANDWIDTH_RAD_S, shelf: float = SHELF_RATIO
) -> np.ndarray:
    """Relative sine amplitude of McRuer's rectangular spectrum: 1 up to ``bandwidth_rad_s``, ``shelf``
    above it (``shape`` for ``sum_of_sines``)."""
    return np.where(np.asarray(omega_rad_s, dtype=float) <= bandwidth_rad_s, 1.0, shelf)


def rectangular_multiples(
    bandwidth_rad_s: float = MCRUER_BANDWIDTH_RAD_S,
    sines: int = 10,
    shelf_sines: int = 6,
    shelf_top_rad_s: float = SHELF_TOP_RAD_S,
    measurement_time_s: float = MEASUREMENT_TIME_S,
) -> tuple[int, ...]:
    """Multiples of 2π/T for McRuer-style forcing: ``sines`` evenly spaced in frequency from ωi/sines to
    ωi (so equal amplitudes are a flat, rectangular spectrum), then ``shelf_sines`` spaced evenly in log
    frequency above ωi up to ``shelf_top_rad_s`` (none for 0). ValueError if the band has fewer bins
    than sines."""
    w0 = 2 * np.pi / measurement_time_s
    top = int(np.floor(bandwidth_rad_s / w0 + 1e-9))
    if sines < 1 or top < sines or shelf_sines < 0:
        raise ValueError(
            f"rectangular forcing: {sines} sines do not fit below {bandwidth_rad_s} rad/s over "
            f"{measurement_time_s} s (bins of {w0:.4g} rad/s)"
        )
    band = np.round(np.linspace(top / sines, top, sines)).astype(int)
    shelf = np.round(np.geomspace(top, shelf_top_rad_s / w0, shelf_sines + 1)[1:]).astype(int)
    ns = tuple(int(n) for n in (*band, *shelf))
    if len(set(ns)) != len(ns):
        raise ValueError(f"rectangular forcing: sines fall in the same bin ({ns})")
    return ns


def rectangular_forcing(
    seed: int,
    std: float = 1.0,
    bandwidth_rad_s: float = MCRUER_BANDWIDTH_RAD_S,
    shelf: float = SHELF_RATIO,
    shelf_sines: int = 6,
    repeats: int = 1,
    phase_trials: int = 200,
) -> SumOfSines:
    """McRuer-style random-appearing forcing: ``rectangular_multiples`` at equal amplitudes up to ωi,
    the shelf at ``shelf`` of that above (``shelf`` or ``shelf_sines`` 0: none), random phases from
    ``seed`` (lowest crest factor of ``sum_of_sines``'s trials), standard deviation ``std`` over the
    81.92 s measurement time (``MEASUREMENT_TIME_S``). ``repeats`` > 1: the same
    signal (phases chosen over one measurement time) over ``repeats`` measurement times, multiples and
    time scaled, so one Fourier transform averages the repetitions."""
    if repeats < 1:
        raise ValueError(f"rectangular forcing: repeats must be ≥ 1, got {repeats}")
    ns = rectangular_multiples(bandwidth_rad_s, shelf_sines=shelf_sines if shelf > 0 else 0)
    gain = functools.partial(rectangular_gain, bandwidth_rad_s=bandwidth_rad_s, shelf=shelf)
    one = sum_of_sines(ns, seed, std, phase_trials=phase_trials, shape=gain)
    return SumOfSines(
        tuple(repeats * n for n in ns), one.amplitudes, one.phases_rad, repeats * MEASUREMENT_TIME_S
    )


def rectangular_forcing_model(
    bandwidth_rad_s: float = MCRUER_BANDWIDTH_RAD_S,
    shelf: float = SHELF_RATIO,
    order: int = 8,
    shelf_top_rad_s: float = SHELF_TOP_RAD_S,
    shelf_order: int = 2,
) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """A shaping filter (numerator, denominator in s, highest power first) whose power spectrum is that
    of McRuer's rectangular forcing: an ``order``-th order Butterworth at ωi, plus (``shelf`` > 0) the
    shelf's ``shelf``² of that power out to a ``shelf_order``-th order Butterworth at ``shelf_top_rad_s``.
    The sum of the two spectra is factored into one stable, minimum-phase filter (the left-half-plane
    roots of the sum's numerator N1(s)N1(−s)D2(s)D2(−s) + shelf²·N2(s)N2(−s)D1(s)D1(−s)), worked in s/ωi
    for conditioning. Ours: the forcing model ``ocm.optimal_control_model`` learns. The shelf's sines are
    spaced in log frequency, so their power per rad/s is below ``shelf``² of the band's (4–9 dB at ωi 4,
    6–12 dB at 2.5, 7–15 dB at 1.5 rad/s, rising to 15 rad/s): learnt at ``shelf`` the shelf is an upper
    bound, left out (0) the lower one."""
    b1, a1 = signal.butter(order, 1.0, analog=True)
    if not shelf > 0:
        num, den = np.atleast_1d(b1), a1
    else:
        b2, a2 = signal.butter(shelf_order, shelf_top_rad_s / bandwidth_rad_s, analog=True)

        def mirror(p: np.ndarray) -> np.ndarray:  # p(−s)
            p = np.atleast_1d(p)
            return p * (-1.0) ** np.arange(len(p) - 1, -1, -1)

        power = np.polyadd(
            np.polymul(np.polymul(b1, mirror(b1)), np.polymul(a2, mirror(a2))),
            shelf**2 * np.polymul(np.polymul(b2, mirror(b2)), np.polymul(a1, mirror(a1))),
        )
        roots = np.roots(power)
        stable = np.real(np.poly(roots[roots.real < 0]))
        num = stable * np.sqrt(np.polyval(power, 0.0)) / abs(np.polyval(stable, 0.0))
        den = np.polymul(a1, a2)
    scale = bandwidth_rad_s ** -np.arange(len(den) - 1, -1, -1.0)  # s/ωi → s
    num = np.atleast_1d(num) * scale[len(den) - len(num) :]
    lead = den[0] * scale[0]
    return tuple(float(c) for c in num / lead), tuple(float(c) for c in den * scale / lead)
