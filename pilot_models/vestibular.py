"""Vestibular models: semicircular canals and otoliths as transfer functions and discrete-time filters.

Models [secondary, after Reid & Nahon / Zacharias; see the project's REFERENCES]:

* semicircular canals, angular rate in, perceived angular rate out::

      ω̂/ω = τa τL s² / ((1 + τa s)(1 + τL s)(1 + τS s))

  with (τL, τS, τa) = roll (6.1, 0.1, 30) s, pitch (5.3, 0.1, 30) s, yaw (10.2, 0.1, 30) s;
* otoliths, specific force in, perceived specific force out::

      f̂/f = K (1 + τa s) / ((1 + τL s)(1 + τS s)),   K = 0.4, τa = 13.2 s, τL = 5.33 s, τS = 0.66 s.

Perception thresholds [recalled]: specific force 0.17 m/s² (x, y) and 0.28 m/s² (z); rotation 3.0, 3.6
and 2.6 deg/s (roll, pitch, yaw). Thresholds are in stimulus units; compare a perceived signal with them
after dividing by the model's mid-band gain (:func:`perception_gain`).

Axes are body FRD: index 0 = x/roll, 1 = y/pitch, 2 = z/yaw. All times in s, rates in rad/s, specific
force in m/s².
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import signal

Array = NDArray[np.float64]


@dataclass(frozen=True)
class CanalParameters:
    """Semicircular-canal time constants, s: long (τL), short (τS) and adaptation (τa)."""

    tau_long_s: float
    tau_short_s: float
    tau_adaptation_s: float


@dataclass(frozen=True)
class OtolithParameters:
    """Otolith gain K (dimensionless) and time constants τa (lead), τL (long), τS (short), s."""

    gain: float
    tau_lead_s: float
    tau_long_s: float
    tau_short_s: float


CANAL_ROLL = CanalParameters(tau_long_s=6.1, tau_short_s=0.1, tau_adaptation_s=30.0)
CANAL_PITCH = CanalParameters(tau_long_s=5.3, tau_short_s=0.1, tau_adaptation_s=30.0)
CANAL_YAW = CanalParameters(tau_long_s=10.2, tau_short_s=0.1, tau_adaptation_s=30.0)
CANALS = (CANAL_ROLL, CANAL_PITCH, CANAL_YAW)
"""Canal parameters per body axis (roll, pitch, yaw)."""

OTOLITH = OtolithParameters(gain=0.4, tau_lead_s=13.2, tau_long_s=5.33, tau_short_s=0.66)

SPECIFIC_FORCE_THRESHOLD_MPS2 = np.array([0.17, 0.17, 0.28])
"""Specific-force perception thresholds per body axis (x, y, z), m/s² [recalled]."""
ANGULAR_RATE_THRESHOLD_RADPS = np.radians([3.0, 3.6, 2.6])
"""Rotation perception thresholds per body axis (roll, pitch, yaw), rad/s [recalled]."""


def canal_transfer_function(params: CanalParameters) -> tuple[Array, Array]:
    """Numerator and denominator (descending powers of s) of the canal model ω̂/ω."""
    ta, tl, ts = params.tau_adaptation_s, params.tau_long_s, params.tau_short_s
    num = np.array([ta * tl, 0.0, 0.0])
    den = np.polymul(np.polymul([ta, 1.0], [tl, 1.0]), [ts, 1.0])
    return num, den


def otolith_transfer_function(params: OtolithParameters = OTOLITH) -> tuple[Array, Array]:
    """Numerator and denominator (descending powers of s) of the otolith model f̂/f."""
    num = params.gain * np.array([params.tau_lead_s, 1.0])
    den = np.polymul([params.tau_long_s, 1.0], [params.tau_short_s, 1.0])
    return num, den


def state_space(num: ArrayLike, den: ArrayLike) -> tuple[Array, Array, Array, Array]:
    """Continuous state-space (A, B, C, D) of a single-input single-output transfer function."""
    A, B, C, D = signal.tf2ss(num, den)
    return A, B, C, D


def frequency_response(num: ArrayLike, den: ArrayLike, omega_radps: ArrayLike) -> NDArray[np.complex128]:
    """Complex frequency response of num/den at the angular frequencies ``omega_radps``."""
    s = 1j * np.asarray(omega_radps, dtype=float)
    return np.polyval(num, s) / np.polyval(den, s)


def perception_gain(num: ArrayLike, den: ArrayLike) -> float:
    """Mid-band (peak) gain |H(jω)| over 0.01–100 rad/s, to put perceived signals in stimulus units.

    Canals: ≈ 1 (between 1/τL and 1/τS). Otoliths: ≈ K·τa/τL ≈ 0.99 (above 1/τL), K = 0.4 at DC.
    """
    return float(np.max(np.abs(frequency_response(num, den, np.logspace(-2, 2, 801)))))


@dataclass(frozen=True)
class DiscreteFilter:
    """A discrete-time SISO filter (Tustin) x[k+1] = A x[k] + B u[k], y[k] = C x[k] + D u[k]."""

    A: Array
    B: Array
    C: Array
    D: Array
    dt_s: float

    @classmethod
    def from_transfer_function(cls, num: ArrayLike, den: ArrayLike, dt_s: float) -> DiscreteFilter:
        """Discretise num/den with the bilinear (Tustin) transform at the step ``dt_s``."""
        if not (np.isfinite(dt_s) and dt_s > 0.0):
            raise ValueError(f"vestibular filter: dt_s must be a positive number of seconds, got {dt_s!r}")
        Ad, Bd, Cd, Dd, _ = signal.cont2discrete(state_space(num, den), dt_s, method="bilinear")
        return cls(Ad, Bd[:, 0], Cd[0], float(Dd[0, 0]), dt_s)

    def run(self, u: ArrayLike) -> Array:
        """Filter a whole history ``u`` (1-D) from rest."""
        u = np.asarray(u, dtype=float)
        _, y, _ = signal.dlsim((self.A, self.B[:, None], self.C[None, :], [[self.D]], self.dt_s), u)
        return y[:, 0]


def perceived_angular_rate(omega_body_radps: ArrayLike, dt_s: float) -> Array:
    """Perceived angular rate (N, 3), rad/s, through the roll, pitch and yaw canals, from rest."""
    omega = np.asarray(omega_body_radps, dtype=float)
    return np.column_stack(
        [
            DiscreteFilter.from_transfer_function(*canal_transfer_function(p), dt_s).run(omega[:, i])
            for i, p in enumerate(CANALS)
        ]
    )


def perceived_specific_force(
    specific_force_body_mps2: ArrayLike, dt_s: float, params: OtolithParameters = OTOLITH
) -> Array:
    """Perceived specific force (N, 3), m/s², through the otoliths on each axis.

    The filter starts in the steady state of the first sample (a pilot sitting still feels gravity,
    not a step of it at t = 0).
    """
    f = np.asarray(specific_force_body_mps2, dtype=float)
    filt = DiscreteFilter.from_transfer_function(*otolith_transfer_function(params), dt_s)
    dc = params.gain
    return np.column_stack([filt.run(f[:, i] - f[0, i]) + dc * f[0, i] for i in range(3)])
