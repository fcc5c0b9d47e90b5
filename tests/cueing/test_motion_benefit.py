"""Judging cueing by the multimodal pilot (cueing/motion_benefit.py): the roll disturbance task with no
motion, one-to-one motion and the sim's classical washout through the Moog preset's safety stage.

40.96 s runs (forcing at multiples of 2π/40.96) keep the test short; bench/bench_multimodal.py flies the
81.92 s forcing.
"""

import numpy as np
import pytest

from cueing import motion_benefit
from cueing.platform import moog_6dof2000e
from cueing.washout import ClassicalParameters, ClassicalWashout, make_algorithm
from pilot_models import elements, forcing, identification, multimodal

DISTURBANCE = forcing.sum_of_sines(
    (3, 6, 12, 19, 26, 36, 51, 69, 86, 113), seed=1, std=motion_benefit.DEFAULT_DISTURBANCE_STD,
    measurement_time_s=40.96,
)  # fmt: skip


def _judged(thresholds: bool) -> dict[str, motion_benefit.ConditionResult]:
    washouts = {"classical": make_algorithm("classical")}
    out = motion_benefit.judge(
        (), disturbance=DISTURBANCE, algorithms=washouts, seed=2, thresholds=thresholds
    )
    return {r.condition: r for r in out}


@pytest.fixture(scope="module")
def results() -> dict[str, motion_benefit.ConditionResult]:
    return _judged(thresholds=True)


def test_felt_through_the_roll_threshold_motion_helps_less_and_the_weak_washout_cue_not_at_all(
    results,
) -> None:
    """What the model shows on 4/s² (default delays 0.25/0.15 s) with the 3°/s roll threshold: one-to-one
    motion raises the identified disturbance crossover by ≈ 0.2 rad/s (measured 2.75 → 2.95; the rule
    2.75 → 2.98), the pilot feeling it 38 % of the time (N 0.385) and keeping its visual lead; the sim's
    classical washout (roll scale 0.07: ≈ 5 % of the roll rate, 0.2°/s RMS) is never felt and its run
    is the no-motion run exactly; the runs identify the rule's own crossover within 0.1 rad/s."""
    still, full, washout = results["no motion"], results["one-to-one"], results["classical"]
    assert full.crossover.omega_c_rad_s - still.crossover.omega_c_rad_s == pytest.approx(0.2, abs=0.1)
    assert full.pilot.threshold_gain == pytest.approx(0.385, abs=0.03)
    assert full.pilot.visual_lead_s == still.pilot.visual_lead_s and full.pilot.motion_gain > 0.1
    assert 0.02 < washout.motion_share < 0.1 and full.motion_share == pytest.approx(1.0, abs=0.02)
    assert washout.pilot.motion_gain == 0.0 and washout.pilot.visual == still.pilot.visual
    assert washout.crossover == still.crossover and washout.rms_error_rad == still.rms_error_rad
    for r in results.values():
        assert r.crossover.omega_c_rad_s == pytest.approx(r.predicted_crossover_rad_s, abs=0.1)
    assert full.rms_error_rad < still.rms_error_rad  # motion helps the tracking too


def test_without_thresholds_motion_helps_more_and_the_weak_washout_cue_is_worth_nothing() -> None:
    """The same without perception thresholds: one-to-one motion raises the identified crossover by
    ≈ 0.4 rad/s (measured 2.75 → 3.14, below the recalled 0.5–1) and drops the visual lead; the
    classical washout's 5 % is used so little (Km < 0.05, the visual gain within 1 %) that the run is
    the no-motion run's within 0.02 rad/s and 0.5 % of RMS error."""
    results = _judged(thresholds=False)
    still, full, washout = results["no motion"], results["one-to-one"], results["classical"]
    assert full.crossover.omega_c_rad_s - still.crossover.omega_c_rad_s == pytest.approx(0.4, abs=0.1)
    assert full.pilot.visual_lead_s < still.pilot.visual_lead_s and full.pilot.threshold_gain == 1.0
    assert washout.pilot.visual_lead_s == still.pilot.visual_lead_s and washout.pilot.motion_gain < 0.05
    assert washout.pilot.visual.gain == pytest.approx(still.pilot.visual.gain, rel=0.01)
    assert washout.crossover.omega_c_rad_s == pytest.approx(still.crossover.omega_c_rad_s, abs=0.02)
    assert washout.rms_error_rad == pytest.approx(still.rms_error_rad, rel=0.005)
    for r in results.values():
        assert r.crossover.omega_c_rad_s == pytest.approx(r.predicted_crossover_rad_s, abs=0.1)


def test_a_washed_out_pitch_cue_is_worth_less_than_one_to_one_motion() -> None:
    """The classical washout's pitch cue (scale 0.58, high-pass at 1.16 rad/s: ≈ 0.49 of the rate at
    crossover, leading it by ≈ 46°) as the rule adapts to it: never above one-to-one motion (before the
    rule counted only the cue's size, it crossed over at 3.55 rad/s against 3.13 by using that lead)."""
    index, canal = motion_benefit.AXES["pitch"]
    learnt = motion_benefit.learnt_motion(make_algorithm("classical"), moog_6dof2000e(), index, 0.02)
    element = elements.double_integrator(motion_benefit.DEFAULT_ELEMENT_GAIN, 0.01)
    w = np.logspace(-1, 1.5, 800)

    def crossover(motion) -> float:
        pilot = multimodal.multimodal_model(element, motion, canal=canal)
        loop = identification.FrequencyResponse(w, pilot.open_loop(element, motion, w))
        return identification.crossover(loop).omega_c_rad_s

    at_crossover = complex(learnt(np.array([2.75]))[0])
    assert abs(at_crossover) == pytest.approx(0.49, abs=0.03)
    assert np.degrees(np.angle(at_crossover)) == pytest.approx(46.0, abs=3.0)
    still, washed, full = crossover(multimodal.no_motion), crossover(learnt), crossover(multimodal.one_to_one)
    assert still <= washed < full - 0.2


def test_the_washout_platform_is_the_sims_pipeline_inside_its_limits(results) -> None:
    """The washout condition's platform: the classical washout and the safety stage at 50 Hz, holding
    its rate between cueing steps; fed a roll-rate step it rolls with the washout's scale and washes out."""
    platform = motion_benefit.WashoutPlatform(ClassicalWashout(), moog_6dof2000e(), 0, 0.01)
    felt = np.array([platform(0.1) for _ in range(500)])
    assert np.all(felt[0::2] == felt[1::2])  # one cueing step every two samples, held
    assert np.max(felt) == pytest.approx(0.1 * ClassicalParameters().angular_rate_scale[0], rel=0.1)
    assert abs(felt[-1]) < 0.1 * np.max(felt)  # washed out after 5 s (high-pass at 1.16 rad/s)
    assert results["classical"].limit_hits == 0


def test_bad_axis_is_named() -> None:
    with pytest.raises(ValueError, match="task axis 'yaw'"):
        motion_benefit.judge(axis="yaw")


def test_the_learnt_motion_of_the_classical_washout_is_its_rotational_channel() -> None:
    """What a pilot in the sim learns of the classical washout in roll (60 Hz host rate, 62.5 Hz as the
    sim at 500 Hz commands it) is its rotational channel, k·s²/(s² + 2ζω s + ω²) on the roll rate (the
    tilt and translation channels see no specific force change): within 0.1 % and 0.2° at the learning
    signal's lines up to 8 rad/s (measured: 0.02° at 7.7 rad/s; the washout's zero-order hold and the
    platform rate's backward difference nearly cancel). Between the lines M is interpolated (log-linear:
    up to 4.5 % off at 1 rad/s, near the high-pass corner, where the lines are an octave apart)."""
    p = ClassicalParameters()
    learnt = motion_benefit.learnt_motion(ClassicalWashout(), moog_6dof2000e(), 0, 0.016)
    w = np.array(motion_benefit.LEARNING_MULTIPLES) * 2 * np.pi / motion_benefit.LEARNING_TIME_S
    w = w[w < 8.0]
    s = 1j * w
    omega, zeta = p.rotational_omega_radps[0], p.rotational_zeta[0]
    channel = p.angular_rate_scale[0] * s**2 / (s**2 + 2 * zeta * omega * s + omega**2)
    ratio = learnt(w) / channel
    assert np.max(np.abs(np.abs(ratio) - 1)) < 1e-3
    assert np.max(np.abs(np.degrees(np.angle(ratio)))) < 0.2
