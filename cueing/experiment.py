"""Run a washout algorithm through the safety stage onto a platform, over a whole motion history.

The pipeline per step: algorithm (exceptions become a fault) → safety stage → leg lengths → forward
kinematics → achieved pose. The platform's motion at its reference point (specific force and angular
rate in its own axes) is derived from the achieved poses by central differences, so the scores judge
what the platform does, after limiting, not what the algorithm asked for.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from cueing.kinematics import euler_rate_matrix, rotation_matrix
from cueing.manoeuvres import G_NED, MotionHistory
from cueing.platform import PlatformGeometry
from cueing.safety import SafetyStage
from cueing.washout.base import WashoutAlgorithm

Array = NDArray[np.float64]
LIMIT_ROUNDING = 1e-9
"""Tolerance of the envelope-violation count: float rounding (m, and relative on speed); 1e-6 relative on
acceleration and jerk, which difference the rounding of the lengths two and three times."""


@dataclass(frozen=True)
class CueingRun:
    """One algorithm on one history: commanded and achieved poses (N, 6), legs (N, 6), platform motion."""

    manoeuvre: str
    algorithm: str
    dt_s: float
    commanded_pose: Array
    leg_lengths_m: Array
    achieved_pose: Array
    platform_specific_force_mps2: Array
    platform_omega_radps: Array
    limit_hits: int
    faults: int
    envelope_violations: int


def run_cueing(
    history: MotionHistory,
    algorithm: WashoutAlgorithm,
    geometry: PlatformGeometry,
    stage: SafetyStage | None = None,
) -> CueingRun:
    """Fly ``history`` through ``algorithm`` and the safety stage onto ``geometry``."""
    stage = stage or SafetyStage(geometry)
    dt = history.dt_s
    state = algorithm.initial_state()
    safety = stage.initial_state()
    n = len(history.omega_body_radps)
    commanded = np.full((n, 6), np.nan)
    legs = np.zeros((n, 6))
    achieved = np.zeros((n, 6))
    faults = 0
    for k in range(n):
        try:
            pose = algorithm.step(
                state, history.specific_force_body_mps2[k], history.omega_body_radps[k], dt
            ).pose
        except (ValueError, ArithmeticError, np.linalg.LinAlgError) as error:
            pose = None
            stage.fault(safety, f"{algorithm.name}: {error}")
            faults += 1
        if pose is not None:
            commanded[k] = pose
        legs[k] = stage.step(safety, pose, dt)
        achieved[k] = stage.achieved_pose(safety)
    f, omega = platform_motion(achieved, dt)
    return CueingRun(
        history.name,
        algorithm.name,
        dt,
        commanded,
        legs,
        achieved,
        f,
        omega,
        safety.limit_hits,
        faults,
        envelope_violations(legs, geometry, dt),
    )


def platform_motion(poses: Array, dt_s: float) -> tuple[Array, Array]:
    """Specific force (N, 3), m/s², and angular rate (N, 3), rad/s, in platform axes, from poses (N, 6)."""
    acceleration = np.gradient(np.gradient(poses[:, :3], dt_s, axis=0), dt_s, axis=0)
    euler_rates = np.gradient(poses[:, 3:], dt_s, axis=0)
    f = np.empty((len(poses), 3))
    omega = np.empty((len(poses), 3))
    for k, (q, a, rate) in enumerate(zip(poses, acceleration, euler_rates, strict=True)):
        R = rotation_matrix(*q[3:])
        f[k] = R.T @ (a - G_NED)
        omega[k] = R.T @ euler_rate_matrix(*q[3:]) @ rate
    return f, omega


def envelope_violations(leg_lengths_m: Array, geometry: PlatformGeometry, dt_s: float) -> int:
    """Samples at which any leg is outside its stroke, speed, acceleration or jerk limit (from rest
    before), the rates being the finite differences of the lengths."""
    legs = np.vstack([np.full((3, 6), geometry.neutral_leg_length_m), leg_lengths_m])
    speed = np.diff(legs, axis=0) / dt_s
    accel = np.diff(speed, axis=0) / dt_s
    jerk = np.diff(accel, axis=0) / dt_s
    bad = (legs[3:] < geometry.leg_length_min_m - LIMIT_ROUNDING) | (
        legs[3:] > geometry.leg_length_max_m + LIMIT_ROUNDING
    )
    bad |= np.abs(speed[2:]) > geometry.leg_speed_max_mps * (1.0 + LIMIT_ROUNDING)
    bad |= np.abs(accel[1:]) > geometry.leg_acceleration_max_mps2 * (1.0 + 1e-6)
    bad |= np.abs(jerk) > geometry.leg_jerk_max_mps3 * (1.0 + 1e-6)
    return int(np.count_nonzero(np.any(bad | ~np.isfinite(legs[3:]), axis=1)))
