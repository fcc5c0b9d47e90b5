"""The standard manoeuvre set as synthetic motion histories at the pilot's head (point-mass kinematics).

Take-off roll, pitch doublet, coordinated turn and turbulence, generated analytically (no airframe:
cueing does not import the simulator). Each history gives the specific force (including gravity) and
the angular rate in body axes FRD; f = Rᵀ(a_ned − g_ned) with the attitude and path acceleration of
a point mass flying the manoeuvre.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from cueing.kinematics import rotation_matrix
from cueing.platform import GRAVITY_MPS2

Array = NDArray[np.float64]
G_NED = np.array([0.0, 0.0, GRAVITY_MPS2])


@dataclass(frozen=True)
class MotionHistory:
    """Motion at the pilot's head: specific force (N, 3), m/s², and angular rate (N, 3), rad/s, body FRD."""

    name: str
    dt_s: float
    specific_force_body_mps2: Array
    omega_body_radps: Array

    @property
    def time_s(self) -> Array:
        """Sample times, s (sample k at k·dt)."""
        return np.arange(len(self.omega_body_radps)) * self.dt_s


def _specific_force(accel_ned: Array, roll: Array, pitch: Array, yaw: Array) -> Array:
    return np.array(
        [
            rotation_matrix(r, p, y).T @ (a - G_NED)
            for a, r, p, y in zip(accel_ned, roll, pitch, yaw, strict=True)
        ]
    )


def _smooth_step(t: Array, start_s: float, duration_s: float) -> Array:
    """0 → 1 with a raised-cosine ramp over ``duration_s`` from ``start_s``."""
    x = np.clip((t - start_s) / duration_s, 0.0, 1.0)
    return 0.5 - 0.5 * np.cos(np.pi * x)


def take_off_roll(dt_s: float = 0.01) -> MotionHistory:
    """30 s: still 2 s, throttle up to 2.5 m/s² over 2 s, acceleration falling with drag, rotation to
    8° nose-up at 2 deg/s from 25 s."""
    t = np.arange(0.0, 30.0, dt_s)
    accel = (2.5 - 0.04 * np.clip(t - 4.0, 0.0, None)) * _smooth_step(t, 2.0, 2.0)
    pitch_rate = np.radians(2.0) * ((t >= 25.0) & (t < 29.0))
    pitch = np.cumsum(pitch_rate) * dt_s
    zeros = np.zeros_like(t)
    a_ned = np.column_stack([accel * np.cos(pitch), zeros, zeros])
    f = _specific_force(a_ned, zeros, pitch, zeros)
    return MotionHistory("take_off_roll", dt_s, f, np.column_stack([zeros, pitch_rate, zeros]))


def pitch_doublet(dt_s: float = 0.01, speed_mps: float = 50.0) -> MotionHistory:
    """12 s at 50 m/s: pitch rate +5 deg/s for 1 s, −5 deg/s for 2 s, +5 deg/s for 1 s, from 1 s.

    The path follows the attitude (constant angle of attack): normal acceleration −V·q.
    """
    t = np.arange(0.0, 12.0, dt_s)
    q = np.radians(5.0) * (
        ((t >= 1.0) & (t < 2.0)) * 1.0 - ((t >= 2.0) & (t < 4.0)) * 1.0 + ((t >= 4.0) & (t < 5.0)) * 1.0
    )
    pitch = np.cumsum(q) * dt_s
    zeros = np.zeros_like(t)
    f = np.column_stack([GRAVITY_MPS2 * np.sin(pitch), zeros, -GRAVITY_MPS2 * np.cos(pitch) - speed_mps * q])
    return MotionHistory("pitch_doublet", dt_s, f, np.column_stack([zeros, q, zeros]))


def coordinated_turn(dt_s: float = 0.01, speed_mps: float = 50.0) -> MotionHistory:
    """25 s at 50 m/s: roll in to 30° at 10 deg/s from 2 s, hold, roll out from 15 s; no sideslip."""
    t = np.arange(0.0, 25.0, dt_s)
    p = np.radians(10.0) * (((t >= 2.0) & (t < 5.0)) * 1.0 - ((t >= 15.0) & (t < 18.0)) * 1.0)
    roll = np.cumsum(p) * dt_s
    turn_rate = GRAVITY_MPS2 * np.tan(roll) / speed_mps
    zeros = np.zeros_like(t)
    f = np.column_stack([zeros, zeros, -GRAVITY_MPS2 / np.cos(roll)])
    omega = np.column_stack([p, turn_rate * np.sin(roll), turn_rate * np.cos(roll)])
    return MotionHistory("coordinated_turn", dt_s, f, omega)


def turbulence(dt_s: float = 0.01, seed: int = 0, duration_s: float = 30.0) -> MotionHistory:
    """Seeded random gust response: first-order (0.5 s) filtered white noise about level flight.

    Standard deviations: specific force 0.3 / 0.5 / 1.0 m/s² (x, y, z), rates 3 / 2 / 1 deg/s.
    """
    rng = np.random.default_rng(seed)
    n = round(duration_s / dt_s)
    sigma = np.array([0.3, 0.5, 1.0, *np.radians([3.0, 2.0, 1.0])])
    tau_s = 0.5
    a = np.exp(-dt_s / tau_s)
    noise = rng.standard_normal((n, 6)) * sigma * np.sqrt(1.0 - a * a)
    x = np.zeros((n, 6))
    for k in range(1, n):
        x[k] = a * x[k - 1] + noise[k]
    x *= _smooth_step(np.arange(n) * dt_s, 0.0, 2.0)[:, None]
    f = x[:, :3] + np.array([0.0, 0.0, -GRAVITY_MPS2])
    return MotionHistory("turbulence", dt_s, f, x[:, 3:])


def standard_manoeuvres(dt_s: float = 0.01, seed: int = 0) -> list[MotionHistory]:
    """Take-off roll, pitch doublet, coordinated turn and turbulence (seeded)."""
    return [take_off_roll(dt_s), pitch_doublet(dt_s), coordinated_turn(dt_s), turbulence(dt_s, seed)]
