"""Stewart-platform kinematics: IK/FK round trips, the Jacobian, the derived Moog-class envelope."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cueing.kinematics import (
    condition_number,
    cross,
    forward_kinematics,
    inverse_kinematics,
    jacobian,
    leg_speeds,
    legs_in_stroke,
    pose_in_envelope,
)
from cueing.platform import MOOG_6DOF2000E_ENVELOPE, PlatformGeometry, load_platform, moog_6dof2000e

GEOMETRY = moog_6dof2000e()
ENV = GEOMETRY.envelope
poses = st.tuples(*(st.floats(lo, hi) for lo, hi in zip(0.6 * ENV.pose_min, 0.6 * ENV.pose_max, strict=True)))


@settings(max_examples=300, deadline=None)
@given(pose=poses, nudge=st.floats(-0.02, 0.02))
def test_forward_kinematics_inverts_inverse_kinematics(pose: tuple, nudge: float) -> None:
    """FK (Newton–Raphson from a nearby last pose) recovers the pose to 1e-9 (NR converges quadratically)."""
    q = np.array(pose)
    found = forward_kinematics(GEOMETRY, inverse_kinematics(GEOMETRY, q), q + nudge)
    assert found == pytest.approx(q, abs=1e-9)


@settings(max_examples=100, deadline=None)
@given(pose=poses, rate=st.tuples(*(st.floats(-1.0, 1.0) for _ in range(6))))
def test_jacobian_matches_finite_differences(pose: tuple, rate: tuple) -> None:
    """Leg speeds J·q̇ equal central differences of IK (step 1e-6: error ~1e-12, tolerance 1e-8)."""
    q, qd = np.array(pose), np.array(rate)
    h = 1e-6
    numeric = (inverse_kinematics(GEOMETRY, q + h * qd) - inverse_kinematics(GEOMETRY, q - h * qd)) / (2 * h)
    assert leg_speeds(GEOMETRY, q, qd) == pytest.approx(numeric, abs=1e-8)


def test_neutral_pose_is_well_conditioned_and_symmetric() -> None:
    assert inverse_kinematics(GEOMETRY, np.zeros(6)) == pytest.approx(
        np.full(6, GEOMETRY.neutral_leg_length_m)
    )
    assert 1.0 <= condition_number(GEOMETRY, np.zeros(6)) < 5.0
    assert np.linalg.matrix_rank(jacobian(GEOMETRY, np.zeros(6))) == 6


def test_workspace_reproduces_the_quoted_single_axis_envelope() -> None:
    """Each quoted single-axis extreme is reachable; 10 % beyond it is not (the stroke is sized to it)."""
    for axis in range(6):
        for bound in (ENV.pose_min[axis], ENV.pose_max[axis]):
            pose = np.zeros(6)
            pose[axis] = bound
            assert pose_in_envelope(GEOMETRY, pose), (axis, bound)
    beyond = [np.eye(6)[axis] * ENV.pose_max[axis] * 1.1 for axis in range(6)]
    assert any(not legs_in_stroke(GEOMETRY, inverse_kinematics(GEOMETRY, pose)) for pose in beyond)
    speeds = np.abs(jacobian(GEOMETRY, np.zeros(6))) * ENV.rate_max
    assert speeds.max() <= GEOMETRY.leg_speed_max_mps
    assert speeds.max() >= GEOMETRY.leg_speed_max_mps / 1.03


def test_forward_kinematics_reports_unreachable_lengths() -> None:
    with pytest.raises(ValueError, match="no convergence"):
        forward_kinematics(GEOMETRY, [0.5, 3.0, 0.5, 3.0, 0.5, 3.0])
    # the top plate in the base joints' plane: every leg horizontal, so no leg length changes with heave
    # (the Jacobian's heave column is exactly zero, whatever LAPACK solves it)
    in_base_plane = [0.0, 0.0, float(GEOMETRY.base_joints_m[0, 2]), 0.0, 0.0, 0.0]
    with pytest.raises(ValueError, match="singular Jacobian"):
        forward_kinematics(GEOMETRY, [1.3] * 6, initial_pose=in_base_plane)


def test_bad_geometry_and_unknown_preset_are_named() -> None:
    with pytest.raises(ValueError, match="base_joints_m"):
        PlatformGeometry(
            "bad",
            np.zeros((5, 3)),
            GEOMETRY.platform_joints_m,
            1.0,
            2.0,
            1.0,
            1.0,
            MOOG_6DOF2000E_ENVELOPE,
            1.0,
        )
    with pytest.raises(ValueError, match="leg_speed_max_mps"):
        PlatformGeometry(
            "bad",
            GEOMETRY.base_joints_m,
            GEOMETRY.platform_joints_m,
            1.0,
            2.0,
            -1.0,
            1.0,
            MOOG_6DOF2000E_ENVELOPE,
            1.0,
        )
    with pytest.raises(ValueError, match="leg_jerk_max_mps3"):
        PlatformGeometry(
            "bad",
            GEOMETRY.base_joints_m,
            GEOMETRY.platform_joints_m,
            1.0,
            2.0,
            1.0,
            1.0,
            MOOG_6DOF2000E_ENVELOPE,
            0.0,
        )
    with pytest.raises(ValueError, match="moog_6dof2000e"):
        load_platform("stewart_9000")


@settings(max_examples=100, deadline=None)
@given(values=st.lists(st.floats(-1e3, 1e3), min_size=30, max_size=30))
def test_cross_is_numpys_cross_on_vectors_rows_and_a_vector_against_rows(values: list) -> None:
    """The kinematics' fast cross product is np.cross's, exactly, for the shapes the cueing code uses."""
    v = np.array(values)
    a, b, rows_a, rows_b = v[:3], v[3:6], v[6:18].reshape(4, 3), v[18:30].reshape(4, 3)
    for x, y in ((a, b), (rows_a, rows_b), (a, rows_b), (rows_a, b)):
        np.testing.assert_array_equal(cross(x, y), np.cross(x, y))
