"""Quaternion helpers and the 6-DOF rigid-body equations over a flat, non-rotating Earth.

State vector (13 plain floats, a tuple), SI units::

    index  0  1  2 | 3  4  5 | 6   7   8   9  | 10 11 12
           n  e  d | u  v  w | qw  qx  qy  qz | p  q  r

``n, e, d`` position in the local NED frame (m, ``d = -altitude``); ``u, v, w`` velocity of the CG
relative to the NED frame, in body axes FRD (m/s); ``qw..qz`` the unit quaternion, scalar first,
rotating body vectors into NED (``v_ned = R(q) v_body``); ``p, q, r`` body angular rates (rad/s).

Gravity is constant, ``g0 = 9.80665 m/s²`` along +d. Body-axis force equations
``m (v̇ + ω × v) = F + m R(q)ᵀ g``; Euler's equations ``I ω̇ + ω × (I ω) = M`` with the full inertia
tensor; quaternion kinematics ``q̇ = ½ q ⊗ (0, ω)``.

Everything here is written with plain floats and :mod:`math` (no small numpy arrays): these
functions run several times per step of a 500 Hz real-time loop.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Final

from simulator.codegen import compile_function, indented

G0_MPS2: Final = 9.80665
"""Standard gravity, m/s² (along +d in NED)."""

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]
Matrix3 = tuple[Vec3, Vec3, Vec3]
State = tuple[float, ...]
"""The 13-element state tuple (see the module docstring)."""

N_STATES: Final = 13
IDX_POS: Final = slice(0, 3)
IDX_VEL: Final = slice(3, 6)
IDX_QUAT: Final = slice(6, 10)
IDX_OMEGA: Final = slice(10, 13)


# --------------------------------------------------------------------------------------------------
# Quaternions
# --------------------------------------------------------------------------------------------------


def quat_normalize(q: Quat) -> Quat:
    """The unit quaternion along ``q``; raises ValueError for a zero or non-finite quaternion."""
    w, x, y, z = q
    n = math.sqrt(w * w + x * x + y * y + z * z)
    if not (n > 0.0 and math.isfinite(n)):
        raise ValueError(f"cannot normalise quaternion {q!r} (norm {n!r})")
    return (w / n, x / n, y / n, z / n)


def quat_multiply(a: Quat, b: Quat) -> Quat:
    """Hamilton product ``a ⊗ b`` (scalar first)."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    )


def quat_conjugate(q: Quat) -> Quat:
    """Conjugate (the inverse of a unit quaternion)."""
    return (q[0], -q[1], -q[2], -q[3])


def quat_to_dcm(q: Quat) -> Matrix3:
    """Rotation matrix ``R(q)`` (rows) with ``v_ned = R v_body``, for a unit quaternion."""
    w, x, y, z = q
    return (
        (1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - w * z), 2.0 * (x * z + w * y)),
        (2.0 * (x * y + w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - w * x)),
        (2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y)),
    )


def rotate_body_to_ned(q: Quat, v: Vec3) -> Vec3:
    """``R(q) v``: a body-axis vector expressed in NED (``q`` a unit quaternion body→NED)."""
    w, x, y, z = q
    a, b, c = v
    return (
        (1.0 - 2.0 * (y * y + z * z)) * a + 2.0 * (x * y - w * z) * b + 2.0 * (x * z + w * y) * c,
        2.0 * (x * y + w * z) * a + (1.0 - 2.0 * (x * x + z * z)) * b + 2.0 * (y * z - w * x) * c,
        2.0 * (x * z - w * y) * a + 2.0 * (y * z + w * x) * b + (1.0 - 2.0 * (x * x + y * y)) * c,
    )


def rotate_ned_to_body(q: Quat, v: Vec3) -> Vec3:
    """``R(q)ᵀ v``: an NED vector expressed in body axes."""
    w, x, y, z = q
    a, b, c = v
    return (
        (1.0 - 2.0 * (y * y + z * z)) * a + 2.0 * (x * y + w * z) * b + 2.0 * (x * z - w * y) * c,
        2.0 * (x * y - w * z) * a + (1.0 - 2.0 * (x * x + z * z)) * b + 2.0 * (y * z + w * x) * c,
        2.0 * (x * z + w * y) * a + 2.0 * (y * z - w * x) * b + (1.0 - 2.0 * (x * x + y * y)) * c,
    )


def quat_to_euler(q: Quat) -> Vec3:
    """Euler angles (roll φ, pitch θ, yaw ψ), rad, z-y-x order, of a unit quaternion body→NED.

    φ and ψ in (-π, π], θ in [-π/2, π/2]. At θ = ±π/2 (gimbal lock) the split between φ and ψ is
    arbitrary; the returned pair still reproduces the attitude.
    """
    w, x, y, z = q
    r21 = 2.0 * (y * z + w * x)  # sin φ cos θ
    r22 = 1.0 - 2.0 * (x * x + y * y)  # cos φ cos θ
    cos_pitch = math.hypot(r21, r22)
    pitch = math.atan2(2.0 * (w * y - x * z), cos_pitch)  # well conditioned, unlike asin near ±π/2
    if cos_pitch < 1e-8:
        # Gimbal lock: the formulas below would be atan2 of rounding noise. Put all of the rotation
        # about the vertical into yaw (roll = 0); exact at θ = ±π/2, error < 1e-8 rad near it.
        yaw = 2.0 * math.atan2(z, w)
        return (0.0, pitch, math.atan2(math.sin(yaw), math.cos(yaw)))
    roll = math.atan2(r21, r22)
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return (roll, pitch, yaw)


def euler_to_quat(roll: float, pitch: float, yaw: float) -> Quat:
    """Unit quaternion body→NED of z-y-x Euler angles (rad): yaw ψ, then pitch θ, then roll φ."""
    cr, sr = math.cos(0.5 * roll), math.sin(0.5 * roll)
    cp, sp = math.cos(0.5 * pitch), math.sin(0.5 * pitch)
    cy, sy = math.cos(0.5 * yaw), math.sin(0.5 * yaw)
    return (
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    )


# --------------------------------------------------------------------------------------------------
# Mass properties and the equations of motion
# --------------------------------------------------------------------------------------------------


def inertia_tensor(
    ixx: float, iyy: float, izz: float, ixy: float = 0.0, ixz: float = 0.0, iyz: float = 0.0
) -> Matrix3:
    """Inertia tensor (kg·m², body axes) from moments and products of inertia.

    Products are defined as ``Ixz = ∫ x z dm`` (the textbook sign), so they enter the tensor negated.
    """
    return ((ixx, -ixy, -ixz), (-ixy, iyy, -iyz), (-ixz, -iyz, izz))


def _invert3(m: Matrix3) -> Matrix3:
    (a, b, c), (d, e, f), (g, h, i) = m
    c00, c01, c02 = e * i - f * h, c * h - b * i, b * f - c * e
    det = a * c00 + b * (f * g - d * i) + c * (d * h - e * g)
    if not (abs(det) > 0.0 and math.isfinite(det)):
        raise ValueError(f"inertia tensor {m!r} is singular")
    k = 1.0 / det
    return (
        (c00 * k, c01 * k, c02 * k),
        ((f * g - d * i) * k, (a * i - c * g) * k, (c * d - a * f) * k),
        ((d * h - e * g) * k, (b * g - a * h) * k, (a * e - b * d) * k),
    )


@dataclass(frozen=True)
class MassProperties:
    """Mass (kg) and inertia tensor about the CG in body axes (kg·m²); the inverse is precomputed.

    Raises ValueError for a non-positive mass, a non-symmetric, singular or non-positive-definite
    tensor.
    """

    mass_kg: float
    inertia_kgm2: Matrix3
    inertia_inverse: Matrix3 = field(init=False, repr=False, compare=False)
    flat: tuple[float, ...] = field(init=False, repr=False, compare=False)
    """The tensor's and the inverse's 18 numbers, row by row (the hot path's one unpack)."""

    def __post_init__(self) -> None:
        if not (self.mass_kg > 0.0 and math.isfinite(self.mass_kg)):
            raise ValueError(f"mass must be positive and finite, got {self.mass_kg!r} kg")
        m = tuple(tuple(float(v) for v in row) for row in self.inertia_kgm2)
        if len(m) != 3 or any(len(row) != 3 for row in m):
            raise ValueError("inertia tensor must be 3 x 3")
        for i in range(3):
            for j in range(i):
                if m[i][j] != m[j][i]:
                    raise ValueError(f"inertia tensor is not symmetric: {m!r}")
        (a, b, c), (_, e, f), (_, _, i) = m
        minors = (a, a * e - b * b, a * (e * i - f * f) - b * (b * i - f * c) + c * (b * f - e * c))
        if not all(v > 0.0 for v in minors):
            raise ValueError(f"inertia tensor is not positive definite: {m!r}")
        object.__setattr__(self, "inertia_kgm2", m)
        object.__setattr__(self, "inertia_inverse", _invert3(m))
        object.__setattr__(self, "flat", sum(m, ()) + sum(self.inertia_inverse, ()))


RIGID_BODY_LOCALS: Final = "u, v, w, qw, qx, qy, qz, p, q, r"
"""The state's velocity, quaternion and rates as the locals the equations' source lines use."""

AIR_RELATIVE_LOCALS: Final = "ua, va, wa, pa, qa, ra"
"""The body velocity (m/s) and rates (rad/s) relative to the air as the locals the forces' source lines
use (the rest of the air-relative state is the state's own)."""

AIR_RELATIVE_OF_STATE_SOURCE: Final = f"{AIR_RELATIVE_LOCALS} = xa[3], xa[4], xa[5], xa[10], xa[11], xa[12]"
"""Source line: :data:`AIR_RELATIVE_LOCALS` read from an air-relative state ``xa``."""

RIGID_BODY_NAMESPACE: Final = {"G0_MPS2": G0_MPS2, "TWO_G0": 2.0 * G0_MPS2}
"""The globals of the equations' source lines (``TWO_G0 * a`` is ``G0_MPS2 * 2.0 * a``: doubling is
exact)."""

ATTITUDE_TERMS_SOURCE: Final = (
    "qxx, qyy, qzz = qx * qx, qy * qy, qz * qz",
    "qxy, qxz, qyz = qx * qy, qx * qz, qy * qz",
    "qwx, qwy, qwz = qw * qx, qw * qy, qw * qz",
    "r20h, r21h, r22 = qxz - qwy, qyz + qwx, 1.0 - 2.0 * (qxx + qyy)",
)
"""The quaternion's products that the rotation matrix R(q) is made of, and its last row (``2 r20h``,
``2 r21h``, ``r22``: the body axes' down components, gravity's direction in body axes), as source
lines over :data:`RIGID_BODY_LOCALS`: computed once for :data:`TRANSLATIONAL_ACCELERATION_SOURCE` and
:data:`RIGID_BODY_RATES_EXPRESSIONS`, which come after them."""

TRANSLATIONAL_ACCELERATION_SOURCE: Final = (
    "du = fx * inv_mass + TWO_G0 * r20h - (q * w - r * v)",
    "dv = fy * inv_mass + TWO_G0 * r21h - (r * u - p * w)",
    "dw = fz * inv_mass + G0_MPS2 * r22 - (p * v - q * u)",
)
"""The body-axis velocity rates ``v̇ = F/m + R(q)ᵀ g − ω × v`` (m/s²) as source lines: ``du, dv, dw``
from the locals ``inv_mass`` (1/kg), ``fx, fy, fz`` (N, body, excluding gravity),
:data:`RIGID_BODY_LOCALS` and :data:`ATTITUDE_TERMS_SOURCE`'s, with :data:`RIGID_BODY_NAMESPACE` bound.
The single copy of these equations: the functions below and the aircraft's generated rates
(:mod:`simulator.airframe`, :mod:`simulator.daveml.aircraft`) are compiled from it."""

INERTIA_NAMES: Final = tuple(f"{m}{i}{j}" for m in "ij" for i in range(3) for j in range(3))
"""The names of :attr:`MassProperties.flat`'s numbers in the equations' source lines: ``i<row><col>``
the tensor's, ``j<row><col>`` its inverse's."""


def rigid_body_rates_source(
    inertia: tuple[float, ...] | None = None,
) -> tuple[tuple[str, ...], tuple[str, ...], dict[str, float]]:
    """(:data:`RIGID_BODY_RATES_SOURCE`, :data:`RIGID_BODY_RATES_EXPRESSIONS`, their globals) for the
    numbers ``inertia`` (:attr:`MassProperties.flat`), bound as the globals :data:`INERTIA_NAMES`, and
    without the terms of its zero elements (the products of inertia of a symmetric aircraft): a zero
    times a finite rate or torque adds ±0, the same number (a diverged, non-finite state stays
    non-finite through the other terms). ``inertia`` None: for any inertia, from the local
    ``inertia``, no globals."""
    zero = set() if inertia is None else {n for n, v in zip(INERTIA_NAMES, inertia, strict=True) if v == 0.0}

    def dot(row: str, variables: tuple[str, str, str]) -> str:
        return " + ".join(f"{row}{k} * {v}" for k, v in enumerate(variables) if f"{row}{k}" not in zero)

    rates, torques = ("p", "q", "r"), ("tx", "ty", "tz")
    lines = (
        *([f"{', '.join(INERTIA_NAMES)} = inertia"] if inertia is None else []),
        f"hx = {dot('i0', rates)}",
        f"hy = {dot('i1', rates)}",
        f"hz = {dot('i2', rates)}",
        "tx = mx - (q * hz - r * hy)",
        "ty = my - (r * hx - p * hz)",
        "tz = mz - (p * hy - q * hx)",
    )
    expressions = (
        "(1.0 - 2.0 * (qyy + qzz)) * u + 2.0 * (qxy - qwz) * v + 2.0 * (qxz + qwy) * w",
        "2.0 * (qxy + qwz) * u + (1.0 - 2.0 * (qxx + qzz)) * v + 2.0 * (qyz - qwx) * w",
        "2.0 * r20h * u + 2.0 * r21h * v + r22 * w",
        "du",
        "dv",
        "dw",
        "0.5 * (-qx * p - qy * q - qz * r)",
        "0.5 * (qw * p + qy * r - qz * q)",
        "0.5 * (qw * q + qz * p - qx * r)",
        "0.5 * (qw * r + qx * q - qy * p)",
        dot("j0", torques),
        dot("j1", torques),
        dot("j2", torques),
    )
    names = {} if inertia is None else dict(zip(INERTIA_NAMES, inertia, strict=True))
    return lines, expressions, names


RIGID_BODY_RATES_SOURCE, RIGID_BODY_RATES_EXPRESSIONS, _ = rigid_body_rates_source()
"""For any inertia: source lines for the torque ``M − ω × I ω`` (tx, ty, tz) from the locals ``inertia``
(:attr:`MassProperties.flat`), ``mx, my, mz`` (N·m, body, about the CG) and :data:`RIGID_BODY_LOCALS`;
then the 13 state rates as source expressions (after :data:`ATTITUDE_TERMS_SOURCE` and those lines,
with ``du, dv, dw`` bound): the position rates ``R(q) v``, the velocity rates, the quaternion rates
``½ q ⊗ (0, ω)`` and the angular accelerations ``I⁻¹ (M − ω × I ω)``."""


translational_acceleration: Callable[[float, State, float, float, float], Vec3] = compile_function(
    "translational_acceleration",
    [
        "def translational_acceleration(inv_mass, x, fx, fy, fz):",
        f"    {RIGID_BODY_LOCALS} = x[3:13]",
        *indented(ATTITUDE_TERMS_SOURCE),
        *indented(TRANSLATIONAL_ACCELERATION_SOURCE),
        "    return du, dv, dw",
    ],
    RIGID_BODY_NAMESPACE,
)
translational_acceleration.__doc__ = """translational_acceleration(inv_mass, x, fx, fy, fz)

Body-axis velocity rates (u̇, v̇, ẇ), m/s², for body force (fx, fy, fz) N excluding gravity at state
``x``: ``v̇ = F/m + R(q)ᵀ g − ω × v`` (:data:`TRANSLATIONAL_ACCELERATION_SOURCE`); ``inv_mass`` is
1/m (1/kg)."""

_assemble_derivatives = compile_function(
    "assemble_derivatives",
    [
        "def assemble_derivatives(inertia, x, du, dv, dw, mx, my, mz):",
        f"    {RIGID_BODY_LOCALS} = x[3:13]",
        *indented(ATTITUDE_TERMS_SOURCE),
        *indented(RIGID_BODY_RATES_SOURCE),
        f"    return ({', '.join(RIGID_BODY_RATES_EXPRESSIONS)})",
    ],
    {},
)


def assemble_derivatives(
    props: MassProperties,
    x: State,
    du: float,
    dv: float,
    dw: float,
    mx: float,
    my: float,
    mz: float,
) -> State:
    """The 13 state rates from the velocity rates (m/s²) and the body moment (mx, my, mz), N·m.

    Adds the position rates ``R(q) v``, the quaternion rates ``½ q ⊗ (0, ω)`` and the angular
    accelerations ``I⁻¹ (M − ω × I ω)`` (:data:`RIGID_BODY_RATES_EXPRESSIONS`).
    """
    return _assemble_derivatives(props.flat, x, du, dv, dw, mx, my, mz)


def derivatives(props: MassProperties, x: State, force_body_n: Vec3, moment_body_nm: Vec3) -> State:
    """The 13 state rates of a rigid body under a body force (N, excluding gravity) and moment (N·m).

    Forces and moments are in body axes about the CG; gravity g0 along +d is added here.
    """
    du, dv, dw = translational_acceleration(1.0 / props.mass_kg, x, *force_body_n)
    return assemble_derivatives(props, x, du, dv, dw, *moment_body_nm)


def rk4_step(derivative_fn: Callable[[State], State], x: State, dt: float) -> State:
    """One classical fixed-step RK4 step of ``ẋ = derivative_fn(x)`` over ``dt`` seconds.

    The quaternion (indices 6–9) is renormalised after the step. ``x`` is a state tuple of 13 or
    more floats (an aircraft's own states follow the rigid body's); ValueError for fewer than 10.
    """
    step = _RK4_STEPS.get(len(x))
    if step is None:
        step = _RK4_STEPS[len(x)] = _compile_rk4(len(x), with_rates=False)
    return step(derivative_fn, x, dt)


def rk4_step_and_rates(derivative_fn: Callable[[State], State], x: State, dt: float) -> tuple[State, State]:
    """:func:`rk4_step` (the same arithmetic) and its first stage ``derivative_fn(x)``, the rates at the
    step's start (what a multistep method needs as its history, :mod:`simulator.integrators`)."""
    step = _RK4_STEPS_AND_RATES.get(len(x))
    if step is None:
        step = _RK4_STEPS_AND_RATES[len(x)] = _compile_rk4(len(x), with_rates=True)
    return step(derivative_fn, x, dt)


_RK4_STEPS: dict[int, Callable[[Callable[[State], State], State, float], State]] = {}
"""RK4 steps by state length: straight-line Python over unpacked locals, twice as fast as loops over
``zip`` for the 13–17 states of a step; the arithmetic is the same, element for element."""
_RK4_STEPS_AND_RATES: dict[int, Callable[[Callable[[State], State], State, float], tuple[State, State]]] = {}
"""The same, returning the first stage too (:func:`rk4_step_and_rates`)."""


def _compile_rk4(n: int, with_rates: bool) -> Callable:
    if n < 10:
        raise ValueError(f"rk4_step needs a state with the quaternion at indices 6-9, got {n} elements")

    def names(prefix: str) -> str:
        return ", ".join(f"{prefix}{k}" for k in range(n))

    def stage(h: str, rates: str) -> str:
        return ", ".join(f"x{k} + {h} * {rates}{k}" for k in range(n))

    lines = [
        "def _rk4(derivative_fn, x, dt):",
        "    h2 = 0.5 * dt",
        f"    {names('x')}, = x",
        "    a = derivative_fn(x)",
        f"    {names('a')}, = a",
        f"    {names('b')}, = derivative_fn(({stage('h2', 'a')},))",
        f"    {names('c')}, = derivative_fn(({stage('h2', 'b')},))",
        f"    {names('d')}, = derivative_fn(({stage('dt', 'c')},))",
        "    h6 = dt / 6.0",
        *(f"    y{k} = x{k} + h6 * (a{k} + 2.0 * (b{k} + c{k}) + d{k})" for k in range(n)),
        *QUATERNION_NORMALISATION_SOURCE,
        f"    return ({names('y')},){', a' if with_rates else ''}",
    ]
    namespace: dict[str, object] = {"math": math}
    exec(compile("\n".join(lines), f"<rk4_step of {n} states>", "exec"), namespace)
    return namespace["_rk4"]  # type: ignore[return-value]


QUATERNION_NORMALISATION_SOURCE: Final = (
    "    norm = math.sqrt(y6 * y6 + y7 * y7 + y8 * y8 + y9 * y9)",
    "    if norm > 0.0:",
    "        k = 1.0 / norm",
    "        y6, y7, y8, y9 = y6 * k, y7 * k, y8 * k, y9 * k",
)
"""Generated-step source lines renormalising the new quaternion ``y6..y9`` (locals, ``math`` bound)."""
