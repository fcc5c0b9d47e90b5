"""The safety stage keeps every leg inside its stroke, speed and acceleration limits, whatever comes in."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cueing.platform import moog_6dof2000e
from cueing.safety import FAULT, SafetyStage

GEOMETRY = moog_6dof2000e()
STAGE = SafetyStage(GEOMETRY)
DT_S = 0.01
ROUNDING = 1e-9
"""Tolerance of the limit checks, m (and m/s, m/s² relative): float rounding only."""


def check_limits(legs: np.ndarray, dt_s: float) -> None:
    """Assert every sample of a leg-length history (N, 6) is within stroke, speed and acceleration."""
    assert np.all(np.isfinite(legs))
    assert legs.min() >= GEOMETRY.leg_length_min_m - ROUNDING
    assert legs.max() <= GEOMETRY.leg_length_max_m + ROUNDING
    speed = np.diff(legs, axis=0) / dt_s
    assert np.abs(speed).max() <= GEOMETRY.leg_speed_max_mps * (1 + ROUNDING)
    accel = np.diff(speed, axis=0) / dt_s
    assert np.abs(accel).max() <= GEOMETRY.leg_acceleration_max_mps2 * (1 + 1e-6)


def run(commands: list, dt_s: float = DT_S, stop_after: int | None = None, settle_steps: int = 0):
    """Feed commands (None = the algorithm raised) through a fresh stage; leg history including rest."""
    state = STAGE.initial_state()
    legs = [state.leg_length_m.copy()]
    for k, command in enumerate(commands):
        if stop_after is not None and k == stop_after:
            STAGE.stop(state)
        legs.append(STAGE.step(state, command, dt_s))
    if stop_after is not None:
        STAGE.stop(state)
    for _ in range(settle_steps):
        legs.append(STAGE.step(state, None if state.mode == FAULT else np.zeros(6), dt_s))
    return state, np.array(legs)


SCALES = np.concatenate([GEOMETRY.envelope.pose_max, GEOMETRY.envelope.pose_max])
wild = st.floats(allow_nan=True, allow_infinity=True, width=64)
scaled = st.floats(-3.0, 3.0)


@st.composite
def adversarial_sequence(draw) -> list:
    """Random walks, steps, NaN bursts, huge values, Nyquist-rate sign flips, failing algorithms."""
    n = draw(st.integers(20, 120))
    kind = draw(st.sampled_from(["random", "step", "nyquist", "wild", "mixed"]))
    amplitude = np.array([draw(scaled) for _ in range(6)]) * GEOMETRY.envelope.pose_max
    commands: list = []
    for k in range(n):
        if kind == "random":
            commands.append(np.array([draw(scaled) for _ in range(6)]) * GEOMETRY.envelope.pose_max)
        elif kind == "step":
            commands.append(amplitude if k >= n // 3 else np.zeros(6))
        elif kind == "nyquist":
            commands.append(amplitude * (-1.0) ** k)
        elif kind == "wild":
            commands.append(np.array([draw(wild) for _ in range(6)]))
        else:
            choice = draw(st.integers(0, 9))
            if choice == 0:
                commands.append(None)
            elif choice == 1:
                commands.append(np.full(6, np.nan))
            elif choice == 2:
                commands.append(np.full(6, 1e300) * (-1.0) ** k)
            else:
                commands.append(amplitude * (-1.0) ** (k // draw(st.integers(1, 5))))
    return commands


@settings(max_examples=1000, deadline=None)
@given(commands=adversarial_sequence(), dt_s=st.sampled_from([1 / 60, 0.01, 0.002]))
def test_legs_never_leave_their_limits(commands: list, dt_s: float) -> None:
    """Thousands of adversarial sequences: stroke, speed and acceleration are never exceeded."""
    _, legs = run(commands, dt_s)
    check_limits(legs, dt_s)


@settings(max_examples=200, deadline=None)
@given(commands=adversarial_sequence(), stop_fraction=st.floats(0.0, 1.0))
def test_after_a_stop_the_platform_returns_to_neutral(commands: list, stop_fraction: float) -> None:
    """Stop at any point of any sequence: back to neutral at rest, inside the limits all the way."""
    stop_after = int(stop_fraction * len(commands))
    state, legs = run(commands, stop_after=stop_after, settle_steps=600)
    check_limits(legs, DT_S)
    assert legs[-1] == pytest.approx(np.full(6, GEOMETRY.neutral_leg_length_m), abs=1e-12)
    assert np.all(state.leg_speed_mps == 0.0)


def test_a_fault_latches_and_returns_to_neutral() -> None:
    """A NaN command or a failing algorithm latches a fault; the platform goes home and stays."""
    commands = [GEOMETRY.envelope.pose_max * 0.5] * 100 + [None] + [GEOMETRY.envelope.pose_max * 0.5] * 400
    state, legs = run(commands)
    check_limits(legs, DT_S)
    assert state.mode == FAULT and "failed" in state.fault_reason
    assert legs[-1] == pytest.approx(np.full(6, GEOMETRY.neutral_leg_length_m), abs=1e-12)
    nan_state, _ = run([np.zeros(6), np.array([0.0, np.nan, 0, 0, 0, 0])])
    assert nan_state.mode == FAULT and "nan" in nan_state.fault_reason


def test_smooth_in_limit_commands_pass_through_unchanged() -> None:
    """A slow swing from rest, well inside the envelope, comes out exactly as commanded (no limit hits)."""
    t = np.arange(500) * DT_S
    poses = np.outer(1.0 - np.cos(0.5 * t), 0.2 * GEOMETRY.envelope.pose_max)
    state = STAGE.initial_state()
    out = np.array([STAGE.step(state, pose, DT_S) for pose in poses])
    from cueing.kinematics import inverse_kinematics

    expected = np.array([inverse_kinematics(GEOMETRY, pose) for pose in poses])
    assert np.max(np.abs(out - expected)) < 1e-12
    assert state.limit_hits == 0
    assert STAGE.achieved_pose(state) == pytest.approx(poses[-1], abs=1e-9)


def test_bad_parameters_are_named() -> None:
    with pytest.raises(ValueError, match="braking_fraction"):
        SafetyStage(GEOMETRY, braking_fraction=1.5)
    with pytest.raises(ValueError, match="dt_s"):
        STAGE.step(STAGE.initial_state(), np.zeros(6), float("nan"))
