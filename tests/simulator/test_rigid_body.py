"""Rigid-body equations and quaternion helpers: conservation laws, frame round trips, free fall."""

from __future__ import annotations

import math
import random

import pytest
from hypothesis import given
from hypothesis import strategies as st

from simulator.codegen import compile_function, indented
from simulator.rigid_body import (
    ATTITUDE_TERMS_SOURCE,
    G0_MPS2,
    RIGID_BODY_LOCALS,
    RIGID_BODY_RATES_EXPRESSIONS,
    RIGID_BODY_RATES_SOURCE,
    MassProperties,
    derivatives,
    euler_to_quat,
    inertia_tensor,
    quat_multiply,
    quat_normalize,
    quat_to_dcm,
    quat_to_euler,
    rigid_body_rates_source,
    rk4_step,
    rotate_body_to_ned,
    rotate_ned_to_body,
)

ZERO = (0.0, 0.0, 0.0)


def matvec(m, v):
    return tuple(sum(m[i][j] * v[j] for j in range(3)) for i in range(3))


# A tumbling body: unequal principal inertias and non-zero products of inertia (kg·m²).
TUMBLER = MassProperties(3.0, inertia_tensor(2.0, 3.5, 5.0, ixy=0.2, ixz=0.6, iyz=-0.3))


def tumble(seconds: float, dt: float):
    x = (0.0, 0.0, -100.0, 0.0, 0.0, 0.0, *euler_to_quat(0.3, -0.2, 1.0), 1.5, -0.7, 2.2)
    for _ in range(round(seconds / dt)):
        x = rk4_step(lambda s: derivatives(TUMBLER, s, ZERO, ZERO), x, dt)
    return x


def momentum_ned(x):
    omega = x[10:13]
    return rotate_body_to_ned(x[6:10], matvec(TUMBLER.inertia_kgm2, omega))


def kinetic_energy(x):
    omega = x[10:13]
    return 0.5 * sum(a * b for a, b in zip(omega, matvec(TUMBLER.inertia_kgm2, omega), strict=True))


def test_torque_free_tumbling_conserves_momentum_and_energy() -> None:
    """20 s at dt = 2 ms. RK4's local error is O(dt⁵): the drift measured is ~1e-12 relative, the
    tolerance 1e-9 relative leaves margin for other platforms' floating point but would catch any
    wrong sign or missing term in Euler's equations (those give errors of order 1)."""
    x0 = (0.0, 0.0, -100.0, 0.0, 0.0, 0.0, *euler_to_quat(0.3, -0.2, 1.0), 1.5, -0.7, 2.2)
    x1 = tumble(20.0, 0.002)
    h0, h1 = momentum_ned(x0), momentum_ned(x1)
    scale = math.sqrt(sum(v * v for v in h0))
    assert max(abs(a - b) for a, b in zip(h0, h1, strict=True)) < 1e-9 * scale
    assert kinetic_energy(x1) == pytest.approx(kinetic_energy(x0), rel=1e-9)
    assert math.sqrt(sum(v * v for v in x1[6:10])) == pytest.approx(1.0, abs=1e-14)
    # It really tumbled (the rates changed a lot), and it fell freely meanwhile.
    assert max(abs(a - b) for a, b in zip(x0[10:13], x1[10:13], strict=True)) > 0.5
    assert x1[2] == pytest.approx(-100.0 + 0.5 * G0_MPS2 * 20.0**2, abs=1e-6)  # rounding over 1e4 steps


def test_free_fall_matches_half_g_t_squared() -> None:
    props = MassProperties(10.0, inertia_tensor(1.0, 1.0, 1.0))
    # Attitude is irrelevant to free fall: the gravity term is rotated into body axes.
    x = (0.0, 0.0, 0.0, 5.0, 0.0, 0.0, *euler_to_quat(0.4, 0.7, -2.0), 0.0, 0.0, 0.0)
    v_ned0 = rotate_body_to_ned(x[6:10], x[3:6])
    t = 3.0
    for _ in range(1500):
        x = rk4_step(lambda s: derivatives(props, s, ZERO, ZERO), x, 0.002)
    expected = tuple(v * t for v in v_ned0)
    assert x[0] == pytest.approx(expected[0], abs=1e-9)
    assert x[1] == pytest.approx(expected[1], abs=1e-9)
    assert x[2] == pytest.approx(expected[2] + 0.5 * G0_MPS2 * t * t, abs=1e-9)
    v_ned = rotate_body_to_ned(x[6:10], x[3:6])
    assert v_ned[2] == pytest.approx(v_ned0[2] + G0_MPS2 * t, abs=1e-9)


def test_constant_body_force_gives_newton_second_law() -> None:
    props = MassProperties(2.0, inertia_tensor(1.0, 2.0, 3.0))
    x = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    d = derivatives(props, x, (4.0, 0.0, -2.0 * G0_MPS2), (0.0, 0.0, 6.0))
    assert d[3:6] == pytest.approx((2.0, 0.0, 0.0))
    assert d[10:13] == pytest.approx((0.0, 0.0, 2.0))


def test_mass_properties_validation() -> None:
    with pytest.raises(ValueError, match="mass"):
        MassProperties(0.0, inertia_tensor(1.0, 1.0, 1.0))
    with pytest.raises(ValueError, match="positive definite"):
        MassProperties(1.0, inertia_tensor(1.0, 1.0, 1.0, ixz=2.0))
    with pytest.raises(ValueError, match="symmetric"):
        MassProperties(1.0, ((1.0, 0.1, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)))
    inv = TUMBLER.inertia_inverse
    for i in range(3):
        for j in range(3):
            value = sum(TUMBLER.inertia_kgm2[i][k] * inv[k][j] for k in range(3))
            assert value == pytest.approx(1.0 if i == j else 0.0, abs=1e-14)


angles = st.floats(-math.pi + 1e-6, math.pi - 1e-6)
pitches = st.floats(-math.pi / 2 + 1e-3, math.pi / 2 - 1e-3)
components = st.floats(-1.0, 1.0)
quaternions = st.tuples(components, components, components, components).filter(
    lambda q: sum(c * c for c in q) > 1e-3
)
vectors = st.tuples(*(st.floats(-1e3, 1e3),) * 3)


@given(angles, pitches, angles)
def test_euler_quaternion_round_trip(roll: float, pitch: float, yaw: float) -> None:
    q = euler_to_quat(roll, pitch, yaw)
    assert math.sqrt(sum(c * c for c in q)) == pytest.approx(1.0, abs=1e-12)
    assert quat_to_euler(q) == pytest.approx((roll, pitch, yaw), abs=1e-6)


@given(quaternions)
def test_quaternion_euler_quaternion_round_trip(q_raw) -> None:
    q = quat_normalize(q_raw)
    back = euler_to_quat(*quat_to_euler(q))
    sign = 1.0 if sum(a * b for a, b in zip(q, back, strict=True)) >= 0.0 else -1.0
    # Near gimbal lock roll and yaw are ill-conditioned, but the rotation itself is still recovered.
    r1, r2 = quat_to_dcm(q), quat_to_dcm(back)
    assert all(r1[i][j] == pytest.approx(r2[i][j], abs=1e-6) for i in range(3) for j in range(3))
    if abs(quat_to_euler(q)[1]) < 1.5:
        assert tuple(sign * c for c in back) == pytest.approx(q, abs=1e-9)


@given(quaternions)
def test_rotation_matrix_is_orthonormal(q_raw) -> None:
    r = quat_to_dcm(quat_normalize(q_raw))
    for i in range(3):
        for j in range(3):
            dot = sum(r[i][k] * r[j][k] for k in range(3))
            assert dot == pytest.approx(1.0 if i == j else 0.0, abs=1e-12)
    det = (
        r[0][0] * (r[1][1] * r[2][2] - r[1][2] * r[2][1])
        - r[0][1] * (r[1][0] * r[2][2] - r[1][2] * r[2][0])
        + r[0][2] * (r[1][0] * r[2][1] - r[1][1] * r[2][0])
    )
    assert det == pytest.approx(1.0, abs=1e-12)


@given(quaternions, vectors)
def test_rotations_agree_and_invert(q_raw, v) -> None:
    q = quat_normalize(q_raw)
    v_ned = rotate_body_to_ned(q, v)
    sandwich = quat_multiply(quat_multiply(q, (0.0, *v)), (q[0], -q[1], -q[2], -q[3]))
    assert v_ned == pytest.approx(sandwich[1:], abs=1e-9)
    assert v_ned == pytest.approx(matvec(quat_to_dcm(q), v), abs=1e-9)
    assert rotate_ned_to_body(q, v_ned) == pytest.approx(v, abs=1e-9)


def test_euler_convention() -> None:
    """Pitch up 90°: the body x axis points up (−d); yaw 90°: body x points east."""
    assert rotate_body_to_ned(euler_to_quat(0.0, math.pi / 2, 0.0), (1.0, 0.0, 0.0)) == pytest.approx(
        (0.0, 0.0, -1.0), abs=1e-12
    )
    assert rotate_body_to_ned(euler_to_quat(0.0, 0.0, math.pi / 2), (1.0, 0.0, 0.0)) == pytest.approx(
        (0.0, 1.0, 0.0), abs=1e-12
    )
    assert rotate_body_to_ned(euler_to_quat(math.pi / 2, 0.0, 0.0), (0.0, 1.0, 0.0)) == pytest.approx(
        (0.0, 0.0, 1.0), abs=1e-12
    )


def test_normalize_rejects_zero() -> None:
    with pytest.raises(ValueError):
        quat_normalize((0.0, 0.0, 0.0, 0.0))


@pytest.mark.parametrize("pitch", [math.pi / 2, -math.pi / 2])
def test_gimbal_lock_still_reproduces_attitude(pitch: float) -> None:
    q = euler_to_quat(0.5, pitch, 0.2)
    roll, pitch_back, yaw = quat_to_euler(q)
    assert roll == 0.0
    assert pitch_back == pytest.approx(pitch, abs=1e-12)
    r1, r2 = quat_to_dcm(q), quat_to_dcm(euler_to_quat(roll, pitch_back, yaw))
    assert all(r1[i][j] == pytest.approx(r2[i][j], abs=1e-12) for i in range(3) for j in range(3))


@pytest.mark.parametrize(
    "inertia",
    [inertia_tensor(2.0, 3.5, 5.0), inertia_tensor(2.0, 3.5, 5.0, ixz=0.6), TUMBLER.inertia_kgm2],
)
def test_rates_without_the_zero_products_of_inertia_are_the_general_ones(inertia) -> None:
    """rigid_body_rates_source(flat) leaves out the terms of the zero inertia elements (the generated
    rates of an aircraft with no or one product of inertia): the same numbers as the general equations
    on 3000 random states, torques and rates."""
    props = MassProperties(3.0, inertia)
    general = compile_function(
        "general",
        [
            "def general(inertia, x, mx, my, mz):",
            f"    {RIGID_BODY_LOCALS} = x[3:13]",
            *indented((*ATTITUDE_TERMS_SOURCE, *RIGID_BODY_RATES_SOURCE)),
            f"    return ({', '.join(RIGID_BODY_RATES_EXPRESSIONS[6:])})",
        ],
        {},
    )
    lines, expressions, names = rigid_body_rates_source(props.flat)
    zeros = sum(v == 0.0 for v in props.flat)
    assert (
        sum(line.count("*") for line in (*lines, *expressions))
        == sum(line.count("*") for line in (*RIGID_BODY_RATES_SOURCE, *RIGID_BODY_RATES_EXPRESSIONS)) - zeros
    )  # one product fewer for each zero element
    specific = compile_function(
        "specific",
        [
            "def specific(inertia, x, mx, my, mz):",
            f"    {RIGID_BODY_LOCALS} = x[3:13]",
            *indented((*ATTITUDE_TERMS_SOURCE, *lines)),
            f"    return ({', '.join(expressions[6:])})",
        ],
        names,
    )
    rng = random.Random(5)
    for _ in range(3000):
        x = (0.0,) * 3 + tuple(rng.uniform(-50.0, 50.0) for _ in range(3))
        x += quat_normalize(tuple(rng.uniform(-1.0, 1.0) for _ in range(4))) + tuple(
            rng.uniform(-3.0, 3.0) for _ in range(3)
        )
        torque = tuple(rng.uniform(-1e4, 1e4) for _ in range(3))
        assert specific(props.flat, x, *torque) == general(props.flat, x, *torque)
