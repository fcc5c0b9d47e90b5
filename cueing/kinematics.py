"""Stewart-platform kinematics: inverse (leg lengths, leg speeds), forward (Newton–Raphson), Jacobian.

Leg i vector l_i = p + R b_i − a_i (REFERENCES: platform joint b_i in the moving frame, base joint a_i in
the fixed frame); length ‖l_i‖. Pose = ``[x_m, y_m, z_m, roll_rad, pitch_rad, yaw_rad]`` relative to
neutral (see :mod:`cueing.platform`); R = Rz(yaw) Ry(pitch) Rx(roll), moving→base.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from cueing.platform import PlatformGeometry

Array = NDArray[np.float64]


def rotation_matrix(roll_rad: float, pitch_rad: float, yaw_rad: float) -> Array:
    """ZYX Euler rotation matrix, moving (body) frame → base frame."""
    cr, sr = math.cos(roll_rad), math.sin(roll_rad)
    cp, sp = math.cos(pitch_rad), math.sin(pitch_rad)
    cy, sy = math.cos(yaw_rad), math.sin(yaw_rad)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def euler_rate_matrix(roll_rad: float, pitch_rad: float, yaw_rad: float) -> Array:
    """E with ω_base = E · [roll_rate, pitch_rate, yaw_rate] for ZYX Euler angles."""
    del roll_rad
    cp, sp = math.cos(pitch_rad), math.sin(pitch_rad)
    cy, sy = math.cos(yaw_rad), math.sin(yaw_rad)
    return np.array([[cy * cp, -sy, 0.0], [sy * cp, cy, 0.0], [-sp, 0.0, 1.0]])


def cross(a: ArrayLike, b: ArrayLike) -> Array:
    """a × b over the last axis, for (3,) vectors or (N, 3) rows: ``np.cross`` without its general
    machinery, which costs ≈ 15 µs on one vector, most of the cueing stage's head-force and Jacobian time."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.shape == b.shape == (3,):  # one vector: in floats
        (a0, a1, a2), (b0, b1, b2) = a.tolist(), b.tolist()
        return np.array((a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0))
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack((a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0), axis=-1)


def _arms_and_legs(geometry: PlatformGeometry, q: Array) -> tuple[Array, Array]:
    """The platform joints about the platform's centre, R b_i, and the leg vectors l_i, both (6, 3) in the
    base frame (m), of pose ``q``."""
    arms = geometry.platform_joints_m @ rotation_matrix(q[3], q[4], q[5]).T
    return arms, q[:3] + arms - geometry.base_joints_m


def _jacobian(q: Array, arms: Array, legs: Array, lengths: Array) -> Array:
    """``jacobian`` from the pose's arms, legs and leg lengths."""
    units = legs / lengths[:, None]
    return np.hstack([units, cross(arms, units) @ euler_rate_matrix(q[3], q[4], q[5])])


def leg_vectors(geometry: PlatformGeometry, pose: ArrayLike) -> Array:
    """The six leg vectors l_i (6, 3), m, base joint → platform joint, in the base frame."""
    return _arms_and_legs(geometry, np.asarray(pose, dtype=float))[1]


def inverse_kinematics(geometry: PlatformGeometry, pose: ArrayLike) -> Array:
    """Leg lengths (6,), m, of a pose."""
    return np.linalg.norm(leg_vectors(geometry, pose), axis=1)


def jacobian(geometry: PlatformGeometry, pose: ArrayLike) -> Array:
    """∂(leg lengths)/∂(pose) (6, 6): leg speeds = J · pose rates (m/s and Euler rates in rad/s)."""
    q = np.asarray(pose, dtype=float)
    arms, legs = _arms_and_legs(geometry, q)
    return _jacobian(q, arms, legs, np.linalg.norm(legs, axis=1))


def twist_jacobian(geometry: PlatformGeometry, pose: ArrayLike) -> Array:
    """∂(leg lengths) per (linear velocity, angular velocity in the base frame) (6, 6)."""
    q = np.asarray(pose, dtype=float)
    arms, legs = _arms_and_legs(geometry, q)
    units = legs / np.linalg.norm(legs, axis=1)[:, None]
    return np.hstack([units, cross(arms, units)])


def condition_number(geometry: PlatformGeometry, pose: ArrayLike) -> float:
    """2-norm condition number of the twist Jacobian; grows without bound near a singularity.

    The angular columns are scaled by the platform joint radius so that both halves are in metres.
    """
    J = twist_jacobian(geometry, pose)
    radius = float(np.mean(np.linalg.norm(geometry.platform_joints_m[:, :2], axis=1)))
    J[:, 3:] /= radius
    return float(np.linalg.cond(J))


def leg_speeds(geometry: PlatformGeometry, pose: ArrayLike, pose_rate: ArrayLike) -> Array:
    """Leg speeds (6,), m/s, of a pose moving at ``pose_rate`` (m/s and Euler rates, rad/s)."""
    return jacobian(geometry, pose) @ np.asarray(pose_rate, dtype=float)


def forward_kinematics(
    geometry: PlatformGeometry,
    leg_lengths_m: ArrayLike,
    initial_pose: ArrayLike | None = None,
    tolerance_m: float = 1e-10,
    max_iterations: int = 20,
) -> Array:
    """The pose whose legs have ``leg_lengths_m``: Newton–Raphson from ``initial_pose`` (the last pose).

    Raises ValueError at a singular Jacobian, or without convergence to ``tolerance_m`` (largest
    leg-length residual) in ``max_iterations`` (unreachable lengths, or a start too far away).
    """
    target = np.asarray(leg_lengths_m, dtype=float)
    q = np.zeros(6) if initial_pose is None else np.array(initial_pose, dtype=float)
    for _ in range(max_iterations):
        arms, legs = _arms_and_legs(geometry, q)  # one evaluation for the residual and the Jacobian
        lengths = np.linalg.norm(legs, axis=1)
        residual = lengths - target
        if np.max(np.abs(residual)) <= tolerance_m:
            return q
        try:
            q = q - np.linalg.solve(_jacobian(q, arms, legs, lengths), residual)
        except np.linalg.LinAlgError:
            raise ValueError(
                f"forward kinematics of {geometry.name!r}: singular Jacobian at {np.round(q, 4).tolist()}"
            ) from None
    residual = inverse_kinematics(geometry, q) - target
    if np.max(np.abs(residual)) <= tolerance_m:
        return q
    raise ValueError(
        f"forward kinematics of {geometry.name!r}: no convergence in {max_iterations} iterations "
        f"(leg-length residual {np.max(np.abs(residual)):.3g} m)"
    )


def pose_in_envelope(geometry: PlatformGeometry, pose: ArrayLike) -> bool:
    """True if every pose axis is within the envelope and every leg within its stroke."""
    q = np.asarray(pose, dtype=float)
    env = geometry.envelope
    if not (np.all(np.isfinite(q)) and np.all(q >= env.pose_min) and np.all(q <= env.pose_max)):
        return False
    return legs_in_stroke(geometry, inverse_kinematics(geometry, q))


def legs_in_stroke(geometry: PlatformGeometry, leg_lengths_m: ArrayLike) -> bool:
    """True if every leg length is within [leg_length_min_m, leg_length_max_m]."""
    lengths = np.asarray(leg_lengths_m, dtype=float)
    return bool(np.all(lengths >= geometry.leg_length_min_m) and np.all(lengths <= geometry.leg_length_max_m))
