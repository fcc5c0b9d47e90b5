"""The washout interface, the pose command it returns, the CG → head transfer, a discretised LTI."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import expm

from cueing.kinematics import cross
from cueing.platform import GRAVITY_MPS2

Array = NDArray[np.float64]

GRAVITY_BODY_AT_REST_MPS2 = np.array([0.0, 0.0, -GRAVITY_MPS2])
"""Specific force felt sitting still and level, body FRD, m/s²."""


@dataclass(frozen=True)
class PoseCommand:
    """A platform pose command with its derivatives, platform frame (NED-like, relative to neutral).

    Attitude is ZYX Euler angles (roll, pitch, yaw), rad, with their rates and accelerations.
    """

    position_m: Array
    velocity_mps: Array
    acceleration_mps2: Array
    attitude_rad: Array
    euler_rate_radps: Array
    euler_acceleration_radps2: Array

    @property
    def pose(self) -> Array:
        """The 6-vector ``[x, y, z, roll, pitch, yaw]`` the kinematics and the safety stage take."""
        return np.concatenate([self.position_m, self.attitude_rad])


class WashoutAlgorithm(Protocol):
    """One interface for every cueing algorithm: immutable parameters, a mutable state."""

    name: str

    def initial_state(self) -> Any:
        """The state of a platform at rest in neutral, with a pilot sitting still."""
        ...

    def step(
        self,
        state: Any,
        specific_force_head_body_mps2: ArrayLike,
        omega_head_body_radps: ArrayLike,
        dt_s: float,
    ) -> PoseCommand:
        """Advance ``state`` by ``dt_s`` (in place) and return the pose command."""
        ...


class NeutralWashout:
    """No motion: the platform holds neutral. The reference every cueing algorithm should beat."""

    name = "neutral"

    def initial_state(self) -> None:
        """No state."""
        return None

    def step(
        self,
        state: None,
        specific_force_head_body_mps2: ArrayLike,
        omega_head_body_radps: ArrayLike,
        dt_s: float,
    ) -> PoseCommand:
        """The neutral pose, at rest."""
        check_inputs(specific_force_head_body_mps2, omega_head_body_radps, dt_s)
        zero = np.zeros(3)
        return PoseCommand(zero, zero, zero, zero, zero, zero)


def head_specific_force(
    specific_force_cg_body_mps2: ArrayLike,
    omega_body_radps: ArrayLike,
    omega_dot_body_radps2: ArrayLike,
    head_from_cg_body_m: ArrayLike,
) -> Array:
    """Specific force at the pilot's head: f_head = f_cg + ω̇ × r + ω × (ω × r), body axes (m/s²).

    ``head_from_cg_body_m`` is r, the head's position relative to the CG in body FRD, m. Works on one
    sample (3,) or on histories (N, 3).
    """
    f = np.asarray(specific_force_cg_body_mps2, dtype=float)
    w = np.asarray(omega_body_radps, dtype=float)
    wd = np.asarray(omega_dot_body_radps2, dtype=float)
    r = np.broadcast_to(np.asarray(head_from_cg_body_m, dtype=float), f.shape)
    return f + cross(wd, r) + cross(w, cross(w, r))


def check_inputs(specific_force: ArrayLike, omega: ArrayLike, dt_s: float) -> tuple[Array, Array]:
    """The inputs as (3,) float arrays; a ValueError naming a bad time step or shape."""
    if not (np.isfinite(dt_s) and dt_s > 0.0):
        raise ValueError(f"washout step: dt_s must be a positive number of seconds, not {dt_s!r}")
    f = np.asarray(specific_force, dtype=float).reshape(-1)
    w = np.asarray(omega, dtype=float).reshape(-1)
    if f.shape != (3,) or w.shape != (3,):
        raise ValueError("washout step: specific force and angular rate must be 3-vectors (body FRD)")
    return f, w


@dataclass(frozen=True)
class ContinuousLTI:
    """ẋ = A x + B u, y = C x + D u; discretised with a zero-order hold on demand."""

    A: Array
    B: Array
    C: Array
    D: Array

    def discretise(self, dt_s: float) -> tuple[Array, Array]:
        """(Ad, Bd) of the zero-order-hold discretisation at ``dt_s``."""
        n, m = self.B.shape
        block = np.zeros((n + m, n + m))
        block[:n, :n] = self.A * dt_s
        block[:n, n:] = self.B * dt_s
        exp = expm(block)
        return exp[:n, :n], exp[:n, n:]


class DiscreteCache:
    """The ZOH discretisation of one system, recomputed only when the time step changes."""

    def __init__(self, system: ContinuousLTI) -> None:
        self.system = system
        self.dt_s = -1.0
        self.Ad = self.Bd = np.zeros((0, 0))

    def at(self, dt_s: float) -> tuple[Array, Array]:
        """(Ad, Bd) at ``dt_s``."""
        if dt_s != self.dt_s:
            self.Ad, self.Bd = self.system.discretise(dt_s)
            self.dt_s = dt_s
        return self.Ad, self.Bd
