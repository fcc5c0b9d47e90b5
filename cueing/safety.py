"""The safety stage between any cueing algorithm and the platform.

Whatever comes in (NaN, inf, steps, wild values, no command at all because the algorithm raised), the
leg lengths that go out stay inside the stroke, the speed limit and the acceleration limit, and move
without position clipping. How:

1. The commanded pose is clamped to the pose envelope and turned into target leg lengths (inverse
   kinematics), clamped to the stroke. A non-finite command, or none, is a *fault*: the target becomes
   the neutral leg length, latched until :meth:`SafetyStage.reset`. :meth:`SafetyStage.stop` does the
   same without a fault.
2. Each leg follows its target through a second-order limiter with a look-ahead braking distance,
   exact in discrete time. With the step update v' = v + a·dt, L' = L + v'·dt, the next speed is kept
   within ±V, within v ± A·dt, and such that L' + v'²/(2·A_b) stays inside the stroke, where A_b < A
   is the braking acceleration. That invariant holds at rest, and braking at A_b from any state that
   satisfies it keeps it (L + v'dt + v'²/2A_b = L + v²/2A_b − A_b dt²/2), so a feasible speed always
   exists: the leg can always stop inside its stroke, whatever the input does next.
3. Toward its target a leg moves at the target's own speed plus a closing speed on the remaining
   error: the largest from which braking at A_b stops on the target, or the whole error in one step
   if that is smaller. Smooth, in-limit commands therefore pass through unchanged (the output is the
   target itself).

Acceleration is bounded by A, hence jerk by 2·A/dt; there are no position clips, so no velocity
steps. Leg limits are the platform's, shrunk by ``stroke_margin_m`` and a 1e-9 relative margin on speed
and acceleration against rounding.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from cueing.kinematics import forward_kinematics, inverse_kinematics
from cueing.platform import PlatformGeometry

Array = NDArray[np.float64]

RUNNING = "running"
STOPPING = "stopping"
FAULT = "fault"


@dataclass
class SafetyState:
    """The mutable state of the safety stage: leg lengths and speeds, mode, counters."""

    leg_length_m: Array
    leg_speed_mps: Array
    target_leg_length_m: Array
    mode: str = RUNNING
    fault_reason: str = ""
    limit_hits: int = 0
    """Steps in which the limiter changed the commanded leg lengths (a cue was lost or distorted)."""
    achieved_pose: Array = field(default_factory=lambda: np.zeros(6))


@dataclass(frozen=True)
class SafetyStage:
    """Immutable limits of the safety stage for one platform (see the module docstring)."""

    geometry: PlatformGeometry
    braking_fraction: float = 0.9
    stroke_margin_m: float = 1e-4

    def __post_init__(self) -> None:
        if not 0.0 < self.braking_fraction < 1.0:
            raise ValueError(f"safety stage: braking_fraction must be in (0, 1), got {self.braking_fraction}")
        stroke = self.geometry.leg_length_max_m - self.geometry.leg_length_min_m
        if not 0.0 <= self.stroke_margin_m < 0.25 * stroke:
            raise ValueError(f"safety stage: stroke_margin_m in [0, stroke/4), not {self.stroke_margin_m}")

    def initial_state(self) -> SafetyState:
        """Platform at rest in the neutral pose."""
        neutral = np.full(6, self.geometry.neutral_leg_length_m)
        return SafetyState(neutral, np.zeros(6), neutral.copy())

    def stop(self, state: SafetyState) -> None:
        """Return to neutral within limits (not a fault); a later :meth:`reset` resumes cueing."""
        if state.mode == RUNNING:
            state.mode = STOPPING

    def reset(self, state: SafetyState) -> None:
        """Accept commands again (after a stop or a fault); the legs keep their present motion."""
        state.mode = RUNNING
        state.fault_reason = ""

    def fault(self, state: SafetyState, reason: str) -> None:
        """Latch a fault: the platform returns to neutral within limits until :meth:`reset`."""
        if state.mode != FAULT:
            state.mode = FAULT
            state.fault_reason = reason

    def target_legs(self, state: SafetyState, pose_command: ArrayLike | None) -> Array:
        """Target leg lengths for a command (neutral when stopping, faulted, or the command is bad)."""
        geometry = self.geometry
        if state.mode == RUNNING:
            if pose_command is None:
                self.fault(state, "no command (the cueing algorithm failed)")
            else:
                pose = np.asarray(pose_command, dtype=float)
                if pose.shape != (6,) or not np.all(np.isfinite(pose)):
                    self.fault(state, f"bad pose command {pose!r}")
                else:
                    env = geometry.envelope
                    legs = inverse_kinematics(geometry, np.clip(pose, env.pose_min, env.pose_max))
                    low, high = self._stroke()
                    return np.clip(legs, low, high)
        return np.full(6, geometry.neutral_leg_length_m)

    def step(self, state: SafetyState, pose_command: ArrayLike | None, dt_s: float) -> Array:
        """Advance one step toward ``pose_command``; returns the leg lengths to send (6,), m."""
        if not (np.isfinite(dt_s) and dt_s > 0.0):
            raise ValueError(f"safety stage: dt_s must be a positive number of seconds, got {dt_s!r}")
        target = self.target_legs(state, pose_command)
        low, high = self._stroke()
        speed_max = self.geometry.leg_speed_max_mps * (1.0 - 1e-9)
        accel_max = self.geometry.leg_acceleration_max_mps2 * (1.0 - 1e-9)
        braking = self.braking_fraction * accel_max
        length, speed = state.leg_length_m, state.leg_speed_mps

        target_speed = (target - state.target_leg_length_m) / dt_s
        error = state.target_leg_length_m - length
        closing = np.minimum(np.abs(error) / dt_s, _stopping_speed(np.abs(error), braking, dt_s))
        wanted = target_speed + np.sign(error) * closing
        upper = np.minimum(speed_max, _stopping_speed(np.maximum(high - length, 0.0), braking, dt_s))
        lower = np.maximum(-speed_max, -_stopping_speed(np.maximum(length - low, 0.0), braking, dt_s))
        new_speed = np.clip(np.clip(wanted, lower, upper), speed - accel_max * dt_s, speed + accel_max * dt_s)
        new_length = length + new_speed * dt_s
        if state.mode == RUNNING and np.max(np.abs(new_length - target)) > 1e-9:
            state.limit_hits += 1
        state.leg_length_m = new_length
        state.leg_speed_mps = new_speed
        state.target_leg_length_m = target
        return new_length.copy()

    def achieved_pose(self, state: SafetyState) -> Array:
        """The pose of the present leg lengths (forward kinematics from the last achieved pose)."""
        state.achieved_pose = forward_kinematics(self.geometry, state.leg_length_m, state.achieved_pose)
        return state.achieved_pose.copy()

    def _stroke(self) -> tuple[float, float]:
        return (
            self.geometry.leg_length_min_m + self.stroke_margin_m,
            self.geometry.leg_length_max_m - self.stroke_margin_m,
        )


def _stopping_speed(distance_m: Array, braking_mps2: float, dt_s: float) -> Array:
    """Largest speed v with v·dt + v²/(2·A_b) ≤ distance: braking from it stops within ``distance_m``."""
    return braking_mps2 * (np.sqrt(dt_s * dt_s + 2.0 * distance_m / braking_mps2) - dt_s)
