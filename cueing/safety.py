"""The safety stage between any cueing algorithm and the platform: a third-order leg limiter.

Whatever comes in (NaN, inf, steps, wild values, no command at all because the algorithm raised), the
leg lengths that go out stay inside the stroke, the speed limit, the acceleration limit and the jerk
limit, measured as the finite differences of the lengths sent, and move without position clipping.

**Target.** The commanded pose is clamped to the pose envelope and turned into target leg lengths
(inverse kinematics), clamped to the stroke. A non-finite command, or none, is a *fault*: the target
becomes the neutral leg length, latched until :meth:`SafetyStage.reset`. :meth:`SafetyStage.stop` does
the same without a fault.

**Limiter.** Per leg, with step h, the state is the length L, speed v and acceleration a of the lengths
sent (v = (L_k − L_{k−1})/h, a = (v_k − v_{k−1})/h exactly). Each step chooses the new acceleration a'
and sends v' = v + a'h, L' = L + v'h; the jerk is (a' − a)/h. Limits V, A, J are the platform's shrunk
by a 1e-9 relative margin against rounding, the stroke [low, high] is shrunk by ``stroke_margin_m``;
braking uses B = βA and a per-step acceleration change δ = βJh (β = ``braking_fraction``). Two
look-ahead functions, both exact sums in discrete time:

* E(x) = h·Σ_{i≥1} max(x − iδ, 0): the speed still gained while an acceleration x ramps down to 0 at δ
  per step (0 for x ≤ 0). With n = ⌊x/δ⌋, E(x) = h(nx − δn(n+1)/2): increasing, convex, E(0) = 0.
* D(v, a) = h·Σ_{k≥1} max(v_k, 0) along the *brake plan* a_k = max(a − kδ, min(a, −B)), v_k = v_{k−1}
  + h·a_k: the forward distance still travelled while braking from (v, a). Non-negative, non-decreasing
  in v and a, finite (the plan ends at a constant −B or harder).

The new acceleration a' must satisfy, on each side (the lower side mirrors the upper, D(−v, −a)):

    (C1) |a' − a| ≤ Jh, |a'| ≤ A                   (C2+) v' + E(a') ≤ V        (C3+) L' + D(v', a') ≤ high

All are intervals in a' (the left sides increase with a'). The state invariant I is (C2±) and (C3±)
at the present state; it holds at rest in neutral (E(0) = D(0, 0) = 0).

**Proof that a feasible a' always exists** (so I holds forever, whatever the input). Let
b↓ = max(a − δ, min(a, −B)), the first step of the brake plan. It satisfies (C1) (|b↓ − a| ≤ δ, b↓ ≥
−A), (C2+) (if a > δ, b↓ = a − δ and v' + E(b↓) = v + h(a − δ) + E(a − δ) = v + E(a) ≤ V; otherwise
b↓ ≤ 0 and v' ≤ v ≤ V) and (C3+): the plan from (v', b↓) is the tail of the plan from (v, a), so
L' + D(v', b↓) = L + D(v, a) − h·max(v', 0) + hv' ≤ L + D(v, a) ≤ high. The mirror b↑ satisfies (C1),
(C2−), (C3−). The two sides never conflict when the stage's size conditions hold (checked per time
step, a ValueError naming the platform otherwise):

    (S1a) Ah + E(A) ≤ V        (S1b) 2δh + E(max(A, 2δ)) ≤ V        (S2) D(V, A) + Vh ≤ (high − low)/2

By (S1a), when v ≥ 0 every a' of (C1) satisfies (C2−) (v' − E(−a') ≥ −Ah − E(A)), and when v < 0 every
one satisfies (C2+). By (S2), when L ≥ (low + high)/2 every a' of (C1) and (C2) satisfies (C3−), and
below the middle every one satisfies (C3+). In the upper half: if v ≥ 0 or b↓ satisfies (C2−), b↓ is
feasible. Otherwise v + hb↓ − E(−b↓) < −V, and then v' + E(b↑) < −V + 2δh + E(−b↓) + E(b↑) ≤ 0 by
(S1b) (E is superadditive and max(−b↓, 0) + max(b↑, 0) ≤ max(A, 2δ)): every speed of the brake plan
from (v', b↑) is ≤ 0, so D = 0, L' ≤ L ≤ high, and b↑ is feasible. The lower half mirrors this. ∎

**Tracking.** Inside those bounds the leg takes the dead-beat acceleration that puts it on the target
this step, ((T − L)/h − v)/h, unless it could then not stop on the target: relative to the target
moving on at its own speed and acceleration (capped at V and A), (C3) with the target for the stroke
end. Smooth, in-limit commands therefore pass through unchanged (the output is the target itself);
after a step or a limit the leg closes on the target at the jerk limit and lands on it without
overshoot. Bounds that bind are found by regula falsi inside the (C1)–(C2) interval, always keeping the
feasible end, so the guarantees do not depend on its precision. Only the stroke end of the leg's own
half is checked: by (S2) the other cannot bind. Two exact shortcuts keep the usual step cheap: (C3) is
not evaluated while L' + D(V, A) cannot reach the end (D is monotone), nor the landing check for legs
on their in-limit target track (their relative motion is zero).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from cueing.kinematics import forward_kinematics, inverse_kinematics
from cueing.platform import PlatformGeometry

Array = NDArray[np.float64]

RUNNING = "running"
STOPPING = "stopping"
FAULT = "fault"
LIMIT_ROUNDING = 1e-9
"""Relative margin taken off the speed, acceleration and jerk limits against float rounding."""
ROOT_ITERATIONS = 8
"""Regula-falsi steps when a look-ahead bound binds (the feasible end is kept whatever the precision)."""
ON_TARGET_TOLERANCE_M = 1e-12
"""Overshoot of the target accepted from the dead-beat step (float rounding of a leg on its target)."""


@dataclass
class SafetyState:
    """The mutable state of the safety stage: leg lengths, speeds and accelerations sent, mode, counters."""

    leg_length_m: Array
    leg_speed_mps: Array
    target_leg_length_m: Array
    mode: str = RUNNING
    fault_reason: str = ""
    limit_hits: int = 0
    """Steps in which the limiter changed the commanded leg lengths (a cue was lost or distorted)."""
    achieved_pose: Array = field(default_factory=lambda: np.zeros(6))
    leg_acceleration_mps2: Array = field(default_factory=lambda: np.zeros(6))
    target_leg_speed_mps: Array = field(default_factory=lambda: np.zeros(6))
    """The target's own speed at the last step (differences of the targets), m/s."""


@dataclass(frozen=True)
class StepLimits:
    """The limiter's figures at one time step (module docstring): h, V, A, J, B, δ, stroke."""

    dt_s: float
    speed_mps: float
    acceleration_mps2: float
    jerk_mps3: float
    braking_mps2: float
    braking_step_mps2: float
    low_m: float
    high_m: float
    plan_steps: Array
    """k·δ for k = 1..M, M steps enough for any brake plan from |a| ≤ A to reach its constant part."""
    max_excursion_m: float = math.inf
    """D(V, A): no state inside (C1) and (C2) has a longer brake-plan excursion (D is monotone)."""

    def ramp_speed(self, x: Array) -> Array:
        """E(x), m/s: speed still gained while acceleration x ramps down to 0 at δ per step."""
        x = np.maximum(x, 0.0)
        n = np.floor(x / self.braking_step_mps2)
        return self.dt_s * (n * x - 0.5 * self.braking_step_mps2 * n * (n + 1.0))

    def largest_acceleration(self, room_mps: Array) -> Array:
        """The largest x with x·h + E(x) ≤ ``room_mps`` (the inverse of an increasing function)."""
        h, delta = self.dt_s, self.braking_step_mps2
        room = np.maximum(room_mps, 0.0)
        n = np.floor(0.5 * (np.sqrt(1.0 + 8.0 * room / (h * delta)) - 1.0))
        x = (room / h + 0.5 * delta * n * (n + 1.0)) / (n + 1.0)
        return np.where(room_mps > 0.0, x, room_mps / h)

    def excursion(self, v: Array, a: Array) -> Array:
        """D(v, a), m: forward distance still travelled along the brake plan from speed v, acceleration a."""
        h = self.dt_s
        hold = np.minimum(a, -self.braking_mps2)
        accelerations = np.maximum(a[..., None] - self.plan_steps, hold[..., None])
        speeds = v[..., None] + h * np.cumsum(accelerations, axis=-1)
        near = h * np.maximum(speeds, 0.0).sum(axis=-1)
        last = speeds[..., -1]
        drop = -h * hold  # speed lost per step once the plan holds its constant deceleration
        q = np.floor(np.maximum(last, 0.0) / drop)
        return near + h * (q * last - 0.5 * drop * q * (q + 1.0))


@dataclass(frozen=True)
class SafetyStage:
    """Immutable limits of the safety stage for one platform (see the module docstring)."""

    geometry: PlatformGeometry
    braking_fraction: float = 0.9
    stroke_margin_m: float = 1e-4
    _limits: dict = field(default_factory=dict, init=False, repr=False, compare=False)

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

    def at_rest_in_neutral(self, state: SafetyState, tolerance: float = 1e-9) -> bool:
        """Legs at the neutral length (m), speed (m/s) and acceleration (m/s²) zero, within ``tolerance``."""
        offset = np.abs(state.leg_length_m - self.geometry.neutral_leg_length_m)
        motion = np.concatenate([np.abs(state.leg_speed_mps), np.abs(state.leg_acceleration_mps2)])
        return bool(offset.max() <= tolerance and motion.max() <= tolerance)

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

    def limits(self, dt_s: float) -> StepLimits:
        """The limiter's figures at time step ``dt_s`` (cached); a ValueError if the size conditions fail."""
        if not (math.isfinite(dt_s) and dt_s > 0.0):
            raise ValueError(f"safety stage: dt_s must be a positive number of seconds, got {dt_s!r}")
        cached = self._limits.get(dt_s)
        if cached is not None:
            return cached
        g = self.geometry
        speed = g.leg_speed_max_mps * (1.0 - LIMIT_ROUNDING)
        accel = g.leg_acceleration_max_mps2 * (1.0 - LIMIT_ROUNDING)
        jerk = g.leg_jerk_max_mps3 * (1.0 - LIMIT_ROUNDING)
        braking = self.braking_fraction * accel
        delta = self.braking_fraction * jerk * dt_s
        low, high = self._stroke()
        steps = math.ceil((accel + braking) / delta) + 1
        plan = StepLimits(
            dt_s, speed, accel, jerk, braking, delta, low, high, delta * np.arange(1.0, steps + 1.0)
        )
        a, two = np.array([accel]), np.array([max(accel, 2.0 * delta)])
        longest = float(plan.excursion(np.array([speed]), a)[0])
        limits = dataclasses.replace(plan, max_excursion_m=longest)
        checks = {
            "S1a": accel * dt_s + float(limits.ramp_speed(a)[0]) - speed,
            "S1b": 2.0 * delta * dt_s + float(limits.ramp_speed(two)[0]) - speed,
            "S2": longest + speed * dt_s - 0.5 * (high - low),
        }
        failed = [name for name, excess in checks.items() if excess > 0.0]
        if failed:
            raise ValueError(
                f"safety stage: platform {g.name!r} at a {dt_s:g} s step fails size condition(s) "
                f"{', '.join(failed)} (cueing/safety.py): its speed limit or stroke is too small for its "
                f"acceleration and jerk limits at this rate; use a shorter step"
            )
        self._limits[dt_s] = limits
        return limits

    def step(self, state: SafetyState, pose_command: ArrayLike | None, dt_s: float) -> Array:
        """Advance one step toward ``pose_command``; returns the leg lengths to send (6,), m."""
        lim = self.limits(dt_s)
        target = self.target_legs(state, pose_command)
        h = dt_s
        length, speed, accel = state.leg_length_m, state.leg_speed_mps, state.leg_acceleration_mps2
        target_speed = (target - state.target_leg_length_m) / h
        target_accel = (target_speed - state.target_leg_speed_mps) / h
        # (C1) and (C2): a closed-form interval for the new acceleration
        lo = np.maximum(
            np.maximum(accel - lim.jerk_mps3 * h, -lim.acceleration_mps2),
            -lim.largest_acceleration(lim.speed_mps + speed),
        )
        hi = np.minimum(
            np.minimum(accel + lim.jerk_mps3 * h, lim.acceleration_mps2),
            lim.largest_acceleration(lim.speed_mps - speed),
        )
        # a leg on its target's in-limit track lands on it with zero relative motion: nothing to check
        on_track = np.all(
            (np.abs(length - state.target_leg_length_m) <= 1e-12)
            & (np.abs(speed - state.target_leg_speed_mps) <= 1e-12)
            & (np.abs(target_speed) <= lim.speed_mps)
            & (np.abs(target_accel) <= lim.acceleration_mps2)
        )
        deadbeat = ((target - length) / h - speed) / h
        if on_track:
            new_accel = np.clip(deadbeat, lo, hi)
        else:
            approach = (target, target_speed, target_accel)
            new_accel = self._tracking(lim, length, speed, approach, np.clip(deadbeat, lo, hi), lo, hi)

        # (C3): the stroke's look-ahead on the leg's own half of the stroke (the other half cannot bind)
        side = np.where(length >= 0.5 * (lim.low_m + lim.high_m), 1.0, -1.0)
        end = np.where(side > 0.0, lim.high_m, lim.low_m)

        def past_the_end(x: Array) -> Array:
            v = speed + x * h
            return side * (length + v * h - end) + lim.excursion(side * v, side * x)

        reach = side * (length + (speed + new_accel * h) * h - end) + lim.max_excursion_m
        if np.any(reach > 0.0):  # only near an end of the stroke can (C3) bind
            new_accel = _back_off(past_the_end, new_accel, np.where(side > 0.0, lo, hi))
        new_speed = speed + new_accel * h
        new_length = length + new_speed * h
        if state.mode == RUNNING and np.max(np.abs(new_length - target)) > 1e-9:
            state.limit_hits += 1
        state.leg_length_m = new_length
        state.leg_speed_mps = new_speed
        state.leg_acceleration_mps2 = new_accel
        state.target_leg_length_m = target
        state.target_leg_speed_mps = target_speed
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

    def _tracking(
        self,
        lim: StepLimits,
        length: Array,
        speed: Array,
        approach: tuple[Array, Array, Array],
        deadbeat: Array,
        lo: Array,
        hi: Array,
    ) -> Array:
        """The acceleration toward the target (its length, speed and acceleration in ``approach``): the
        ``deadbeat`` one unless the leg could then not stop on the target."""
        h = lim.dt_s
        target, target_speed, target_accel = approach
        moving = np.clip(target_speed, -lim.speed_mps, lim.speed_mps)
        turning = np.clip(target_accel, -lim.acceleration_mps2, lim.acceleration_mps2)
        side = np.where(target >= length, 1.0, -1.0)  # the direction of approach

        def overshoot(x: Array) -> Array:
            """How far past the target (m, in the direction of approach) the leg would stop."""
            v = speed + x * h
            relative_accel = np.clip(x - turning, -lim.acceleration_mps2, lim.acceleration_mps2)
            ahead = side * (length + v * h - target)
            return ahead + lim.excursion(side * (v - moving), side * relative_accel) - ON_TARGET_TOLERANCE_M

        return _back_off(overshoot, deadbeat, np.where(side > 0.0, lo, hi))


def _back_off(excess: Callable[[Array], Array], x: Array, limit: Array) -> Array:
    """Per leg, move ``x`` toward ``limit`` just far enough that ``excess(x) ≤ 0`` (``excess`` monotone
    along the way); legs already at ``excess ≤ 0`` keep ``x``, legs where even ``limit`` fails get
    ``limit``. Regula falsi (Illinois) over [limit, x], :data:`ROOT_ITERATIONS` steps, always keeping an
    end that satisfies the condition, so the result does not depend on how well it converged."""
    f_wrong = excess(x)
    bad = f_wrong > 0.0
    if not bad.any():
        return x
    f_ok = excess(limit)
    search = bad & (f_ok <= 0.0)
    ok, wrong = limit.copy(), x.copy()
    f_ok, f_wrong = np.where(search, f_ok, -1.0), np.where(search, f_wrong, 1.0)
    last = np.zeros_like(x)  # +1: the feasible end moved last step, -1: the other end
    for _ in range(ROOT_ITERATIONS if search.any() else 0):
        trial = wrong - f_wrong * (wrong - ok) / (f_wrong - f_ok)
        f_trial = excess(trial)
        fine = f_trial <= 0.0
        # Illinois: the end kept twice in a row has its value halved, so neither end stalls
        f_wrong = np.where(fine & (last > 0.0), 0.5 * f_wrong, f_wrong)
        f_ok = np.where(~fine & (last < 0.0), 0.5 * f_ok, f_ok)
        ok, f_ok = np.where(fine, trial, ok), np.where(fine, f_trial, f_ok)
        wrong, f_wrong = np.where(fine, wrong, trial), np.where(fine, f_wrong, f_trial)
        last = np.where(fine, 1.0, -1.0)
    return np.where(search, ok, np.where(bad, limit, x))
