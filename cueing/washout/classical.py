"""Classical washout (Reid & Nahon style): scale and limit, high-pass translation, tilt coordination.

Channels, per the project's REFERENCES:

* translational: the scaled, limited specific-force deviation f_s (body) is rotated into the platform
  frame by the present platform attitude and gravity is added back, a = R(β) f_s + g; each axis goes
  through a third-order high-pass s³/((s² + 2ζωn s + ωn²)(s + ωb)) and a double integration, so a
  sustained acceleration gives an onset cue and the platform washes back to neutral;
* tilt coordination: a second-order low-pass of the scaled surge and sway specific force sets the
  tilt θ = asin(f_x/g), φ = −asin(f_y/g), reached at no more than the tilt-rate limit (≈ 3 deg/s,
  Groen & Bles 2004: tilt stays unnoticed below it);
* rotational: the scaled body rates through a second-order high-pass, integrated (body rates are
  taken as Euler rates: a small-angle simplification), plus the tilt.

All parameters are data (:class:`ClassicalParameters`); the defaults are tuned against the perceived-error
metric (see there), several outside the REFERENCES' typical ranges.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import block_diag

from cueing.kinematics import rotation_matrix
from cueing.platform import GRAVITY_MPS2
from cueing.washout.base import (
    GRAVITY_BODY_AT_REST_MPS2,
    ContinuousLTI,
    DiscreteCache,
    PoseCommand,
    check_inputs,
)

Array = NDArray[np.float64]
GRAVITY_NED_MPS2 = np.array([0.0, 0.0, GRAVITY_MPS2])


def _vector(value: ArrayLike) -> Array:
    return np.asarray(value, dtype=float)


@dataclass(frozen=True)
class ClassicalParameters:
    """Classical-washout parameters; 3-vectors are per body axis (x, y, z) or (roll, pitch, yaw).

    The scales, high-pass frequencies and tilt low-pass are tuned (``flightloop cueing tune``, Moog
    preset, 60 Hz, the standard manoeuvre set, two rounds of 150 and 130 evaluations), the tilt-rate
    limit held at the ≈ 3 deg/s perception threshold. Perceived-error cost (threshold units) 5.20
    against 5.86 for the untuned values (scales 0.5, high-pass 2 / 2 / 2.5 and 1 rad/s, tilt 5 rad/s):
    take-off roll 2.24 (3.65), pitch doublet 8.47 (9.56), coordinated turn 5.64 (5.80), turbulence
    4.45 (4.42); no motion costs 6.62, 9.55, 5.67, 4.47, so every manoeuvre now beats it. Little roll
    (a rolled platform tilts gravity into a false lateral cue in a coordinated turn), strong pitch,
    a yaw channel that hardly washes out (0.048 rad/s), a stiff surge/sway high-pass (6 rad/s) with a
    fast tilt, and almost no heave. The free optimum (5.06) tilts at 5 deg/s and is worse than no
    motion in turbulence.
    """

    specific_force_scale: Array = field(default_factory=lambda: _vector([0.89, 0.89, 0.089]))
    specific_force_limit_mps2: Array = field(default_factory=lambda: _vector([3.0, 3.0, 3.0]))
    translational_omega_radps: Array = field(default_factory=lambda: _vector([6.0, 6.0, 0.25]))
    translational_zeta: Array = field(default_factory=lambda: _vector([1.0, 1.0, 1.0]))
    translational_break_radps: Array = field(default_factory=lambda: _vector([0.2, 0.2, 0.2]))
    tilt_omega_radps: float = 8.6
    tilt_zeta: float = 1.0
    tilt_rate_limit_radps: float = float(np.radians(3.0))
    angular_rate_scale: Array = field(default_factory=lambda: _vector([0.07, 0.58, 0.14]))
    rotational_omega_radps: Array = field(default_factory=lambda: _vector([1.16, 1.16, 0.048]))
    rotational_zeta: Array = field(default_factory=lambda: _vector([1.0, 1.0, 1.0]))

    def __post_init__(self) -> None:
        for name, value in self.__dict__.items():
            array = np.asarray(value, dtype=float)
            expected = () if name.startswith("tilt_") else (3,)
            if array.shape != expected or not np.all(np.isfinite(array)):
                raise ValueError(f"classical washout: field {name} must be {expected or 'a number'}, finite")
            if name.endswith(("_radps", "_zeta", "_limit_mps2")) and not np.all(array > 0.0):
                raise ValueError(f"classical washout: field {name} must be > 0")
            object.__setattr__(self, name, array if expected else float(array))


def _translational(omega: float, zeta: float, brk: float) -> ContinuousLTI:
    """Position, velocity, acceleration of the 3rd-order high-passed, double-integrated input."""
    d = np.polymul([1.0, 2.0 * zeta * omega, omega * omega], [1.0, brk])
    A = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-d[3], -d[2], -d[1]]])
    C = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-d[3], -d[2], -d[1]]])
    return ContinuousLTI(A, np.array([[0.0], [0.0], [1.0]]), C, np.array([[0.0], [0.0], [1.0]]))


def _second_order(omega: float, zeta: float) -> tuple[Array, Array]:
    return np.array([[0.0, 1.0], [-omega * omega, -2.0 * zeta * omega]]), np.array([[0.0], [1.0]])


def _lowpass(omega: float, zeta: float) -> ContinuousLTI:
    A, B = _second_order(omega, zeta)
    return ContinuousLTI(A, B, np.array([[omega * omega, 0.0]]), np.zeros((1, 1)))


def _rotational(omega: float, zeta: float) -> ContinuousLTI:
    """Angle and rate of the 2nd-order high-passed rate input."""
    A, B = _second_order(omega, zeta)
    C = np.array([[0.0, 1.0], [-omega * omega, -2.0 * zeta * omega]])
    return ContinuousLTI(A, B, C, np.array([[0.0], [1.0]]))


def _stack(parts: list[ContinuousLTI]) -> ContinuousLTI:
    return ContinuousLTI(*(block_diag(*(getattr(p, name) for p in parts)) for name in "ABCD"))


@dataclass
class ClassicalState:
    """Filter states, tilt angles (roll, pitch) and the last attitude and Euler rates."""

    filters: DiscreteCache
    x: Array
    tilt_rad: Array = field(default_factory=lambda: np.zeros(2))
    attitude_rad: Array = field(default_factory=lambda: np.zeros(3))
    euler_rate_radps: Array = field(default_factory=lambda: np.zeros(3))


class ClassicalWashout:
    """Classical washout with its parameters (see the module docstring)."""

    name = "classical"

    def __init__(self, params: ClassicalParameters | None = None) -> None:
        self.params = params or ClassicalParameters()
        p = self.params
        self.system = _stack(
            [
                _translational(
                    p.translational_omega_radps[i], p.translational_zeta[i], p.translational_break_radps[i]
                )
                for i in range(3)
            ]
            + [_lowpass(p.tilt_omega_radps, p.tilt_zeta)] * 2
            + [_rotational(p.rotational_omega_radps[i], p.rotational_zeta[i]) for i in range(3)]
        )

    def initial_state(self) -> ClassicalState:
        """At rest in neutral, the tilt low-pass settled on a level, still pilot."""
        return ClassicalState(DiscreteCache(self.system), np.zeros(self.system.A.shape[0]))

    def step(
        self,
        state: ClassicalState,
        specific_force_head_body_mps2: ArrayLike,
        omega_head_body_radps: ArrayLike,
        dt_s: float,
    ) -> PoseCommand:
        """One step of the classical washout; ``state`` is advanced in place."""
        f, w = check_inputs(specific_force_head_body_mps2, omega_head_body_radps, dt_s)
        p = self.params
        limit = p.specific_force_limit_mps2
        f_dev = np.clip(p.specific_force_scale * (f - GRAVITY_BODY_AT_REST_MPS2), -limit, limit)
        a_platform = (
            rotation_matrix(*state.attitude_rad) @ (f_dev + GRAVITY_BODY_AT_REST_MPS2) + GRAVITY_NED_MPS2
        )
        u = np.concatenate([a_platform, f_dev[:2], p.angular_rate_scale * w])

        Ad, Bd = state.filters.at(dt_s)
        state.x = Ad @ state.x + Bd @ u
        y = self.system.C @ state.x + self.system.D @ u
        # outputs: x, v, a of surge/sway/heave (9); tilt low-pass f_x, f_y (2); angle, rate per rotation (6)
        position, velocity, acceleration = y[0:9:3], y[1:9:3], y[2:9:3]
        f_low = y[9:11]
        angle_hp, rate_hp = y[11:17:2], y[12:17:2]

        ratio = np.clip(f_low / GRAVITY_MPS2, -1.0, 1.0)
        tilt_target = np.array([-np.arcsin(ratio[1]), np.arcsin(ratio[0])])
        max_change = p.tilt_rate_limit_radps * dt_s
        change = np.clip(tilt_target - state.tilt_rad, -max_change, max_change)
        state.tilt_rad = state.tilt_rad + change
        tilt_rate = np.append(change / dt_s, 0.0)

        attitude = angle_hp + np.append(state.tilt_rad, 0.0)
        rate = rate_hp + tilt_rate
        angular_acceleration = (rate - state.euler_rate_radps) / dt_s
        state.attitude_rad = attitude
        state.euler_rate_radps = rate
        return PoseCommand(position, velocity, acceleration, attitude, rate, angular_acceleration)
