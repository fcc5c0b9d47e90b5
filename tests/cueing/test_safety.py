"""The safety stage keeps every leg inside its stroke, speed, acceleration and jerk limits, whatever
comes in, and its look-ahead invariant holds at every step (see :mod:`cueing.safety`)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cueing.kinematics import inverse_kinematics
from cueing.platform import moog_6dof2000e
from cueing.safety import FAULT, SafetyStage

GEOMETRY = moog_6dof2000e()
STAGE = SafetyStage(GEOMETRY)
DT_S = 0.01
RATES_DT_S = [1 / 60, 0.01, 0.002]
ROUNDING = 1e-9
"""Tolerance of the stroke check, m: float rounding only."""
DIFFERENCE_ROUNDING = 1e-6
"""Relative tolerance of speed, acceleration and jerk from differenced lengths: a 1.3 m length rounds to
2e-16 m, which differenced three times at 500 Hz is 3e-8 m/s³, 3e-10 of the jerk limit; 1e-6 is ample."""
PEAKS: dict[str, float] = {"speed": 0.0, "acceleration": 0.0, "jerk": 0.0}
"""Largest |speed|, |acceleration|, |jerk| seen by the property tests, as fractions of the limits."""


def limit_ratios(legs: np.ndarray, dt_s: float) -> dict[str, float]:
    """Largest |speed|, |acceleration| and |jerk| of a leg-length history (N, 6) over the limits."""
    speed = np.diff(legs, axis=0) / dt_s
    accel = np.diff(speed, axis=0) / dt_s
    jerk = np.diff(accel, axis=0) / dt_s
    return {
        "speed": float(np.abs(speed).max() / GEOMETRY.leg_speed_max_mps),
        "acceleration": float(np.abs(accel).max() / GEOMETRY.leg_acceleration_max_mps2),
        "jerk": float(np.abs(jerk).max() / GEOMETRY.leg_jerk_max_mps3),
    }


def check_limits(legs: np.ndarray, dt_s: float) -> None:
    """Assert every sample of a leg-length history (N, 6), starting at rest, is within all four limits."""
    assert np.all(np.isfinite(legs))
    assert legs.min() >= GEOMETRY.leg_length_min_m - ROUNDING
    assert legs.max() <= GEOMETRY.leg_length_max_m + ROUNDING
    ratios = limit_ratios(np.vstack([legs[:1], legs[:1], legs]), dt_s)  # at rest before the first sample
    for name, ratio in ratios.items():
        PEAKS[name] = max(PEAKS[name], ratio)
        assert ratio <= 1.0 + DIFFERENCE_ROUNDING, (name, ratio)


def check_invariant(states: np.ndarray, dt_s: float) -> None:
    """The stage's invariant I at every step: |a| ≤ A, (C2±) speed and (C3±) stroke look-ahead.

    ``states`` (3, N, 6): leg lengths, speeds and accelerations after each step."""
    lim = STAGE.limits(dt_s)
    L, v, a = states
    assert np.all(np.abs(a) <= lim.acceleration_mps2 * (1 + 1e-12))
    assert np.all(v + lim.ramp_speed(a) <= lim.speed_mps * (1 + 1e-9))
    assert np.all(v - lim.ramp_speed(-a) >= -lim.speed_mps * (1 + 1e-9))
    assert np.all(L + lim.excursion(v, a) <= lim.high_m + 1e-12)
    assert np.all(L - lim.excursion(-v, -a) >= lim.low_m - 1e-12)


def run(commands: list, dt_s: float = DT_S, stop_after: int | None = None, settle_steps: int = 0):
    """Feed commands (None = the algorithm raised) through a fresh stage, then check the invariant at
    every step; returns the state and the leg history including the rest before."""
    state = STAGE.initial_state()
    legs = [state.leg_length_m.copy()]
    states = []

    def step(command) -> None:
        legs.append(STAGE.step(state, command, dt_s))
        states.append((state.leg_length_m, state.leg_speed_mps, state.leg_acceleration_mps2))

    for k, command in enumerate(commands):
        if stop_after is not None and k == stop_after:
            STAGE.stop(state)
        step(command)
    if stop_after is not None:
        STAGE.stop(state)
    resting = 0
    for _ in range(settle_steps):  # until at rest for 5 steps in a row
        step(None if state.mode == FAULT else np.zeros(6))
        resting = resting + 1 if STAGE.at_rest_in_neutral(state, tolerance=0.0) else 0
        if resting == 5:
            break
    check_invariant(np.array(states).transpose(1, 0, 2), dt_s)
    return state, np.array(legs)


SPECIAL = np.array([np.nan, np.inf, -np.inf, 1e300, -1e300, 0.0, 5e-324, 1e6, -1e6])
"""Values a broken algorithm might send."""


@st.composite
def adversarial_sequence(draw) -> list:
    """Random walks, steps, NaN bursts, huge values, Nyquist-rate sign flips, failing algorithms, and
    full-stroke bang-bang at a period that drives a leg hard into its ends; hypothesis draws the kind,
    length, amplitude and period, and a seed for the per-step values."""
    n = draw(st.integers(20, 120))
    kind = draw(st.sampled_from(["random", "step", "nyquist", "wild", "mixed", "bang"]))
    amplitude = np.array(draw(st.lists(st.floats(-3.0, 3.0), min_size=6, max_size=6)))
    amplitude *= GEOMETRY.envelope.pose_max
    period = draw(st.integers(1, 40))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    flips = (-1.0) ** (np.arange(n) // period)
    if kind == "random":
        return list(rng.uniform(-3.0, 3.0, (n, 6)) * GEOMETRY.envelope.pose_max)
    if kind == "step":
        return [amplitude if k >= n // 3 else np.zeros(6) for k in range(n)]
    if kind == "nyquist":
        return [amplitude * (-1.0) ** k for k in range(n)]
    if kind == "wild":
        return list(np.where(rng.random((n, 6)) < 0.5, rng.choice(SPECIAL, (n, 6)), rng.normal(0, 1, (n, 6))))
    if kind == "bang":
        return [np.sign(amplitude) * 10.0 * flip for flip in flips]
    commands: list = []
    for k, choice in enumerate(rng.integers(0, 10, n)):
        if choice == 0:
            commands.append(None)
        elif choice == 1:
            commands.append(np.full(6, np.nan))
        elif choice == 2:
            commands.append(np.full(6, 1e300) * (-1.0) ** k)
        else:
            commands.append(amplitude * (-1.0) ** (k // rng.integers(1, 6)))
    return commands


@settings(max_examples=1000, deadline=None)
@given(commands=adversarial_sequence(), dt_s=st.sampled_from(RATES_DT_S))
def test_legs_never_leave_their_limits(commands: list, dt_s: float) -> None:
    """A thousand adversarial sequences at 60, 100 and 500 Hz: stroke, speed, acceleration and jerk
    are never exceeded, and the look-ahead invariant holds after every step."""
    _, legs = run(commands, dt_s)
    check_limits(legs, dt_s)


@settings(max_examples=200, deadline=None)
@given(
    commands=adversarial_sequence(),
    stop_fraction=st.floats(0.0, 1.0),
    dt_s=st.sampled_from(RATES_DT_S),
)
def test_after_a_stop_the_platform_returns_to_neutral(
    commands: list, stop_fraction: float, dt_s: float
) -> None:
    """Stop at any point of any sequence: back to neutral at rest, inside all four limits all the way."""
    stop_after = int(stop_fraction * len(commands))
    state, legs = run(commands, dt_s, stop_after=stop_after, settle_steps=round(2.0 / dt_s))
    check_limits(legs, dt_s)
    assert legs[-1] == pytest.approx(np.full(6, GEOMETRY.neutral_leg_length_m), abs=1e-12)
    assert STAGE.at_rest_in_neutral(state, tolerance=1e-12)


def test_the_property_tests_drive_the_legs_to_their_limits() -> None:
    """The adversarial sequences above reach every limit (so the checks were not vacuous): a full-stroke
    bang-bang at 60 Hz uses the whole speed, acceleration and jerk range."""
    commands = [np.array([10.0, 0, 10.0, 0, 0, 0]) * (-1.0) ** (k // 30) for k in range(240)]
    _, legs = run(commands, 1 / 60)
    check_limits(legs, 1 / 60)
    ratios = limit_ratios(legs, 1 / 60)
    assert min(ratios.values()) > 0.999, ratios
    assert max(PEAKS.values()) <= 1.0 + DIFFERENCE_ROUNDING


def test_a_step_is_taken_at_the_jerk_limit_not_as_an_acceleration_step() -> None:
    """A step in the command: the old second-order stage stepped the acceleration by up to 2A in one
    step; now it ramps at J per second, so the acceleration moves by at most J·dt a step."""
    dt_s = 1 / 60
    commands = [np.zeros(6)] * 5 + [GEOMETRY.envelope.pose_max * np.array([1, 0, 0, 0, 0, 0])] * 120
    _, legs = run(commands, dt_s)
    accel = np.diff(legs, n=2, axis=0) / dt_s**2
    assert np.abs(np.diff(accel, axis=0)).max() <= GEOMETRY.leg_jerk_max_mps3 * dt_s * (1 + 1e-6)
    assert np.abs(accel).max() > 0.99 * GEOMETRY.leg_acceleration_max_mps2  # the step is still fast
    expected = inverse_kinematics(GEOMETRY, commands[-1])
    assert legs[-1] == pytest.approx(expected, abs=1e-12)  # and lands on the target, no overshoot left
    surge_leg = np.argmax(np.abs(expected - GEOMETRY.neutral_leg_length_m))
    direction = np.sign(expected[surge_leg] - GEOMETRY.neutral_leg_length_m)
    assert np.max(direction * (legs[:, surge_leg] - expected[surge_leg])) <= 1e-12


def test_a_fault_latches_and_returns_to_neutral() -> None:
    """A NaN command or a failing algorithm latches a fault; the platform goes home and stays."""
    commands = [GEOMETRY.envelope.pose_max * 0.5] * 100 + [None] + [GEOMETRY.envelope.pose_max * 0.5] * 400
    state, legs = run(commands)
    check_limits(legs, DT_S)
    assert state.mode == FAULT and "failed" in state.fault_reason
    assert legs[-1] == pytest.approx(np.full(6, GEOMETRY.neutral_leg_length_m), abs=1e-12)
    nan_state, _ = run([np.zeros(6), np.array([0.0, np.nan, 0, 0, 0, 0])])
    assert nan_state.mode == FAULT and "nan" in nan_state.fault_reason


@pytest.mark.parametrize("dt_s", RATES_DT_S)
def test_smooth_in_limit_commands_pass_through_unchanged(dt_s: float) -> None:
    """A slow swing from rest, well inside the envelope, comes out exactly as commanded (no limit hits)."""
    t = np.arange(round(5.0 / dt_s)) * dt_s
    poses = np.outer(1.0 - np.cos(0.5 * t), 0.2 * GEOMETRY.envelope.pose_max)
    state = STAGE.initial_state()
    out = np.array([STAGE.step(state, pose, dt_s) for pose in poses])
    expected = np.array([inverse_kinematics(GEOMETRY, pose) for pose in poses])
    assert np.max(np.abs(out - expected)) < 1e-12
    assert state.limit_hits == 0
    assert STAGE.achieved_pose(state) == pytest.approx(poses[-1], abs=1e-9)


def test_bad_parameters_are_named() -> None:
    with pytest.raises(ValueError, match="braking_fraction"):
        SafetyStage(GEOMETRY, braking_fraction=1.5)
    with pytest.raises(ValueError, match="dt_s"):
        STAGE.step(STAGE.initial_state(), np.zeros(6), float("nan"))
    # at 20 Hz the Moog's speed range is too small for its acceleration and jerk limits (S1b)
    with pytest.raises(ValueError, match=r"moog_6dof2000e.*0\.05 s step.*S1b"):
        STAGE.step(STAGE.initial_state(), np.zeros(6), 0.05)
