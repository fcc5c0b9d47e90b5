"""Cueing metrics and the run harness: known signals give known scores; real runs stay in the envelope."""

from __future__ import annotations

import numpy as np
import pytest

from cueing.experiment import platform_motion, run_cueing
from cueing.manoeuvres import pitch_doublet, standard_manoeuvres
from cueing.metrics import correlation, delay_s, false_cues, rms_error, score, workspace_use
from cueing.platform import GRAVITY_MPS2, moog_6dof2000e
from cueing.washout import ClassicalWashout, NeutralWashout, OptimalWashout

GEOMETRY = moog_6dof2000e()


def test_error_correlation_and_delay_of_known_signals() -> None:
    t = np.arange(0, 20, 0.01)
    a = np.column_stack([np.sin(t), np.cos(0.7 * t)])
    assert rms_error(a, a) == pytest.approx([0.0, 0.0])
    assert rms_error(a, a + 0.5) == pytest.approx([0.5, 0.5])
    assert correlation(a, 3 * a + 1) == pytest.approx([1.0, 1.0])
    assert correlation(a, -a) == pytest.approx([-1.0, -1.0])
    assert correlation(a, np.ones_like(a)) == pytest.approx([0.0, 0.0])
    late = np.sin(t - 0.23)
    assert delay_s(np.sin(t), late, 0.01) == pytest.approx(0.23)
    assert delay_s(np.sin(t), np.sin(t + 0.1), 0.01) == pytest.approx(-0.1)
    assert np.isnan(delay_s(np.sin(t), np.zeros_like(t), 0.01))
    slow = np.sin(2 * np.pi * t / 20.0)  # 2 s late, searched within 1 s: the best lag is the search's end
    assert np.isnan(delay_s(slow, np.sin(2 * np.pi * (t - 2.0) / 20.0), 0.01))
    assert delay_s(slow, np.sin(2 * np.pi * (t - 0.5) / 20.0), 0.01) == pytest.approx(0.5)


def test_false_cues_count_wrong_sign_motion_above_threshold() -> None:
    aircraft = np.array([[1.0], [1.0], [0.0], [-1.0], [0.05]])
    platform = np.array([[0.5], [-0.5], [0.5], [-0.5], [0.05]])
    # sample 1: wrong sign above threshold; sample 2: a cue of nothing; sample 4: below threshold
    assert false_cues(aircraft, platform, [0.1]).tolist() == [2]


def test_workspace_use_is_the_fraction_of_stroke_used() -> None:
    neutral = np.full((3, 6), GEOMETRY.neutral_leg_length_m)
    assert workspace_use(neutral, GEOMETRY) == 0.0
    full = neutral.copy()
    full[1, 2] = GEOMETRY.leg_length_max_m
    assert workspace_use(full, GEOMETRY) == pytest.approx(1.0)


def test_platform_motion_of_a_held_tilt_is_gravity_in_platform_axes() -> None:
    poses = np.tile([0.0, 0.0, 0.0, 0.0, 0.1, 0.0], (50, 1))
    f, omega = platform_motion(poses, 0.01)
    assert f[10] == pytest.approx([GRAVITY_MPS2 * np.sin(0.1), 0.0, -GRAVITY_MPS2 * np.cos(0.1)])
    assert np.abs(omega).max() < 1e-12


class Crashing(ClassicalWashout):
    """Raises after a while, as a buggy algorithm would."""

    name = "crashing"

    def step(self, state, specific_force_head_body_mps2, omega_head_body_radps, dt_s):
        if state.x[0] != 0.0 and abs(state.attitude_rad[1]) > 0.005:
            raise ArithmeticError("diverged")
        return super().step(state, specific_force_head_body_mps2, omega_head_body_radps, dt_s)


def test_runs_stay_inside_the_envelope_and_cueing_beats_no_motion() -> None:
    """Classical and optimal on the pitch doublet: no envelope violation after the safety stage, and a
    perceived angular-rate error below the no-motion reference's."""
    history = pitch_doublet()
    reference = score(history, run_cueing(history, NeutralWashout(), GEOMETRY), GEOMETRY)
    for algorithm in (ClassicalWashout(), OptimalWashout()):
        run = run_cueing(history, algorithm, GEOMETRY)
        scores = score(history, run, GEOMETRY)
        assert run.envelope_violations == 0 and run.faults == 0
        assert scores.perceived_angular_rate_error_radps < reference.perceived_angular_rate_error_radps
        assert scores.perceived_correlation_angular_rate[1] > 0.5
        assert 0.0 < scores.workspace_use <= 1.0
    crashed = run_cueing(history, Crashing(), GEOMETRY)
    assert crashed.faults > 0 and crashed.envelope_violations == 0
    assert crashed.leg_lengths_m[-1] == pytest.approx(np.full(6, GEOMETRY.neutral_leg_length_m), abs=1e-9)


def test_standard_manoeuvres_are_what_they_say() -> None:
    take_off, doublet, turn, gusts = standard_manoeuvres()
    roll = take_off.time_s < 25.0
    assert take_off.specific_force_body_mps2[roll, 0].max() == pytest.approx(2.5, abs=0.01)
    assert np.sum(doublet.omega_body_radps[:, 1]) * doublet.dt_s == pytest.approx(0.0, abs=1e-9)
    level_turn = turn.specific_force_body_mps2[int(10 / turn.dt_s)]
    assert level_turn == pytest.approx([0.0, 0.0, -GRAVITY_MPS2 / np.cos(np.radians(30.0))], rel=1e-3)
    assert np.std(gusts.specific_force_body_mps2[:, 2]) == pytest.approx(1.0, rel=0.3)
    assert np.array_equal(gusts.omega_body_radps, standard_manoeuvres()[3].omega_body_radps), "seeded"
