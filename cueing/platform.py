"""Stewart-platform geometry and limits as immutable data, with a Moog 6DOF2000E-class preset.

Frames. The platform frame is NED-like and fixed to the base: x forward, y right, z down, origin at the
motion reference point of the upper platform in its neutral pose. A pose is the 6-vector
``[x_m, y_m, z_m, roll_rad, pitch_rad, yaw_rad]`` of the moving platform relative to neutral (ZYX Euler
angles, rotation moving→base). Base joints ``a_i`` are in the base frame (so they sit at z > 0, below
the upper platform); platform joints ``b_i`` are in the moving frame, relative to the reference point.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

LEG_LIMIT_FIELDS = (
    "leg_length_min_m",
    "leg_length_max_m",
    "leg_speed_max_mps",
    "leg_acceleration_max_mps2",
    "leg_jerk_max_mps3",
)
POSE_NAMES = ("x_m", "y_m", "z_m", "roll_rad", "pitch_rad", "yaw_rad")
GRAVITY_MPS2 = 9.80665


@dataclass(frozen=True)
class PoseEnvelope:
    """Per-axis pose envelope: position/angle bounds, rate and acceleration limits (SI, pose order)."""

    pose_min: Array
    pose_max: Array
    rate_max: Array
    acceleration_max: Array

    def __post_init__(self) -> None:
        for name in ("pose_min", "pose_max", "rate_max", "acceleration_max"):
            value = np.asarray(getattr(self, name), dtype=float)
            if value.shape != (6,) or not np.all(np.isfinite(value)):
                raise ValueError(f"platform envelope: field {name} must be 6 finite numbers, got {value!r}")
            object.__setattr__(self, name, value)
        if not np.all(self.pose_min < 0.0) or not np.all(self.pose_max > 0.0):
            raise ValueError("platform envelope: pose_min must be < 0 and pose_max > 0 on every axis")
        if not np.all(self.rate_max > 0.0) or not np.all(self.acceleration_max > 0.0):
            raise ValueError("platform envelope: rate_max and acceleration_max must be > 0 on every axis")


@dataclass(frozen=True)
class PlatformGeometry:
    """A six-legged Stewart platform: joints, neutral pose and actuator limits.

    ``base_joints_m`` (6, 3): lower joints in the base frame; ``platform_joints_m`` (6, 3): upper
    joints in the moving frame, relative to the motion reference point. Leg i joins base joint i to
    platform joint i. Leg limits are on length (m), speed (m/s), acceleration (m/s²) and jerk (m/s³).
    """

    name: str
    base_joints_m: Array
    platform_joints_m: Array
    leg_length_min_m: float
    leg_length_max_m: float
    leg_speed_max_mps: float
    leg_acceleration_max_mps2: float
    envelope: PoseEnvelope
    leg_jerk_max_mps3: float
    neutral_leg_length_m: float = field(init=False)

    def __post_init__(self) -> None:
        for name in ("base_joints_m", "platform_joints_m"):
            value = np.asarray(getattr(self, name), dtype=float)
            if value.shape != (6, 3) or not np.all(np.isfinite(value)):
                raise ValueError(f"platform {self.name!r}: field {name} must be 6×3 finite numbers (m)")
            object.__setattr__(self, name, value)
        for name in LEG_LIMIT_FIELDS:
            value = float(getattr(self, name))
            if not (np.isfinite(value) and value > 0.0):
                raise ValueError(f"platform {self.name!r}: field {name} must be positive, not {value}")
            object.__setattr__(self, name, value)
        neutral = np.linalg.norm(self.platform_joints_m - self.base_joints_m, axis=1)
        if np.ptp(neutral) > 1e-9:
            raise ValueError(f"platform {self.name!r}: legs must have equal lengths in the neutral pose")
        length = float(neutral[0])
        if not self.leg_length_min_m < length < self.leg_length_max_m:
            raise ValueError(
                f"platform {self.name!r}: neutral leg length {length:.4f} m is outside "
                f"[leg_length_min_m, leg_length_max_m] = [{self.leg_length_min_m}, {self.leg_length_max_m}]"
            )
        object.__setattr__(self, "neutral_leg_length_m", length)


def hexapod_joints(radius_m: float, pair_half_angle_rad: float, first_pair_rad: float, z_m: float) -> Array:
    """Six joints on a circle in three pairs, 120° apart, each pair ±half-angle about its centre (m)."""
    centres = first_pair_rad + np.radians([0.0, 0.0, 120.0, 120.0, 240.0, 240.0])
    angles = centres + pair_half_angle_rad * np.array([-1.0, 1.0, -1.0, 1.0, -1.0, 1.0])
    return np.column_stack([radius_m * np.cos(angles), radius_m * np.sin(angles), np.full(6, z_m)])


def symmetric_hexapod(
    name: str,
    base_radius_m: float,
    base_half_angle_rad: float,
    platform_radius_m: float,
    platform_half_angle_rad: float,
    neutral_height_m: float,
    envelope: PoseEnvelope,
    margin: float = 0.02,
    acceleration_onset_s: float = 0.05,
) -> PlatformGeometry:
    """A symmetric 6-3 style hexapod whose leg limits are sized to reach ``envelope``.

    Legs pair base joint k with the platform joint of the neighbouring pair, the usual crossing layout.
    The stroke covers every single-axis extreme of the envelope (each axis alone, the others at
    neutral), the leg speed limit covers every single-axis rate limit at neutral, and the leg
    acceleration limit every single-axis acceleration limit at neutral, each with ``margin`` (fraction)
    added. Combined extremes then exceed the stroke, as on real platforms. The leg jerk limit lets a
    leg go from rest to its full acceleration in ``acceleration_onset_s`` (s).
    """
    from cueing.kinematics import inverse_kinematics, jacobian

    base = hexapod_joints(base_radius_m, base_half_angle_rad, 0.0, neutral_height_m)
    top = hexapod_joints(platform_radius_m, platform_half_angle_rad, np.radians(60.0), 0.0)
    top = np.roll(top, 1, axis=0)
    neutral = float(np.linalg.norm(top[0] - base[0]))
    provisional = PlatformGeometry(name, base, top, 0.5 * neutral, 2.0 * neutral, 1.0, 1.0, envelope, 1.0)
    extremes = [*np.diag(envelope.pose_min), *np.diag(envelope.pose_max)]
    lengths = np.array([inverse_kinematics(provisional, pose) for pose in extremes])
    J = jacobian(provisional, np.zeros(6))
    speed = np.max(np.abs(J) * envelope.rate_max[None, :])
    accel = np.max(np.abs(J) * envelope.acceleration_max[None, :])
    if not (np.isfinite(acceleration_onset_s) and acceleration_onset_s > 0.0):
        raise ValueError(
            f"platform {name!r}: acceleration_onset_s must be positive, not {acceleration_onset_s}"
        )
    return PlatformGeometry(
        name=name,
        base_joints_m=base,
        platform_joints_m=top,
        leg_length_min_m=neutral - (neutral - lengths.min()) * (1.0 + margin),
        leg_length_max_m=neutral + (lengths.max() - neutral) * (1.0 + margin),
        leg_speed_max_mps=float(speed * (1.0 + margin)),
        leg_acceleration_max_mps2=float(accel * (1.0 + margin)),
        envelope=envelope,
        leg_jerk_max_mps3=float(accel * (1.0 + margin) / acceleration_onset_s),
    )


MOOG_6DOF2000E_ENVELOPE = PoseEnvelope(
    pose_min=np.array([-0.241, -0.259, -0.178, *np.radians([-21.0, -22.0, -22.0])]),
    pose_max=np.array([0.259, 0.259, 0.178, *np.radians([21.0, 22.0, 22.0])]),
    rate_max=np.array([0.5, 0.5, 0.3, *np.radians([30.0, 30.0, 40.0])]),
    acceleration_max=np.array(
        [0.6 * GRAVITY_MPS2, 0.6 * GRAVITY_MPS2, 0.5 * GRAVITY_MPS2, *np.radians([500.0, 500.0, 400.0])]
    ),
)
"""Moog 6DOF2000E single-axis envelope [secondary: vendor figures quoted in interface code]: surge
+0.259/−0.241 m, sway ±0.259 m, heave ±0.178 m, roll ±21°, pitch ±22°, yaw ±22°; rates 0.5/0.5/0.3 m/s,
30/30/40 deg/s; accelerations ±0.6 g surge/sway, 500/500/400 deg/s². Heave acceleration is quoted as
−0.5 g…+0.7 g; the symmetric 0.5 g (the smaller) is used."""


MOOG_ACCELERATION_ONSET_S = 0.05
"""ASSUMED (no published figure): time for a Moog-class leg to reach its full acceleration from rest, s."""


def moog_6dof2000e() -> PlatformGeometry:
    """A Moog 6DOF2000E-class platform.

    Moog publishes the envelope (above) but not the joint positions. This geometry is derived, not
    measured: base joints on a 1.2 m radius circle in pairs ±8° apart, upper joints on a 0.8 m radius
    in pairs ±8° apart, 1.0 m neutral height (joint plane to joint plane), sized by
    :func:`symmetric_hexapod` so that every quoted single-axis extreme, rate and acceleration is just
    reachable (2 % margin). Its workspace therefore reproduces the quoted envelope, axis by axis.

    Leg jerk: ASSUMED, not published. Moog quotes no jerk limit (nor does the project's REFERENCES);
    the preset lets a leg reach its full acceleration from rest in :data:`MOOG_ACCELERATION_ONSET_S`
    = 50 ms, the rise time of a stiff electric actuator's position loop of ≈ 6 Hz bandwidth (the
    servo model of :mod:`simulator.platform_node`), i.e. 5.41 m/s² / 0.05 s ≈ 108 m/s³.
    """
    return symmetric_hexapod(
        name="moog_6dof2000e",
        base_radius_m=1.2,
        base_half_angle_rad=np.radians(8.0),
        platform_radius_m=0.8,
        platform_half_angle_rad=np.radians(8.0),
        neutral_height_m=1.0,
        envelope=MOOG_6DOF2000E_ENVELOPE,
        acceleration_onset_s=MOOG_ACCELERATION_ONSET_S,
    )


PLATFORMS = {"moog_6dof2000e": moog_6dof2000e}
"""Platform presets by name."""


def load_platform(name: str) -> PlatformGeometry:
    """The preset called ``name``; a ValueError naming the known presets otherwise."""
    try:
        return PLATFORMS[name]()
    except KeyError:
        raise ValueError(f"unknown platform {name!r}; known: {', '.join(sorted(PLATFORMS))}") from None
