"""Pursuit tracking: target and output displayed apart, a pilot with a target feedforward, and the
identification of its two paths from one run with target and disturbance forcing.

40.96 s runs (4096 samples at 100 Hz) with 20 s of run-in, as in test_identification_and_crossover."""

import numpy as np
import pytest

from pilot_models import elements, forcing, identification, synthetic, tracking

DT = 0.01
T_S = 40.96
DISTURBANCE = forcing.sum_of_sines((3, 6, 12, 19, 26, 36, 51, 69, 86, 113), seed=1, measurement_time_s=T_S)
TARGET = forcing.sum_of_sines((2, 7, 14, 21, 27, 37, 52, 70, 97, 115), seed=2, measurement_time_s=T_S)
ELEMENTS = [elements.gain(2.0, DT), elements.integrator(1.5, DT), elements.double_integrator(3.0, DT)]


@pytest.mark.parametrize("element", ELEMENTS, ids=lambda e: e.name)
def test_both_paths_of_a_pursuit_pilot_are_identified(element) -> None:
    """No remnant. The error path at the disturbance frequencies is exact to 0.2 % (what is left is the
    run-in's transient); the target path needs the error path interpolated to the target frequencies
    (they interleave with the disturbance's): within 3 % and 2.5° of the feedforward as discretised."""
    pilot = synthetic.pursuit_model(element)
    run = tracking.run_pursuit(pilot, element, TARGET, DISTURBANCE, run_in_s=20.0)
    found = identification.identify_pursuit(run.error, run.control, run.target, TARGET, DISTURBANCE)
    feedback = pilot.feedback.discrete_frequency_response(found.feedback.omega_rad_s, DT)
    np.testing.assert_allclose(found.feedback.values, feedback, rtol=2e-3)
    ratio = found.feedforward.values / pilot.feedforward.discrete_frequency_response(TARGET.omega_rad_s, DT)
    assert np.max(np.abs(np.abs(ratio) - 1)) < 0.03
    assert np.max(np.abs(np.degrees(np.angle(ratio)))) < 2.5


@pytest.mark.parametrize("element", ELEMENTS, ids=lambda e: e.name)
def test_pursuit_tracks_the_target_better_than_compensatory(element) -> None:
    """The same crossover-model error path with and without the feedforward: the error power at the
    target frequencies falls to 0.20 (K), 0.35 (K/s), 0.38 (K/s²) of the compensatory run's; the
    disturbance's, which the feedforward does not see, stays the same."""
    pilot = synthetic.pursuit_model(element)
    pursuit = tracking.run_pursuit(pilot, element, TARGET, DISTURBANCE, run_in_s=20.0)
    compensatory = tracking.run_compensatory(pilot.feedback, element, TARGET, DISTURBANCE, run_in_s=20.0)

    def power(run: tracking.TrackingRun, forcing_: forcing.SumOfSines) -> float:
        return float(np.sum(np.abs(identification.fourier_at(run.error, forcing_.multiples)) ** 2))

    assert power(pursuit, TARGET) < 0.45 * power(compensatory, TARGET)
    assert power(pursuit, DISTURBANCE) == pytest.approx(power(compensatory, DISTURBANCE), rel=1e-3)


def test_a_pursuit_pilot_s_target_path_keeps_the_double_zero_at_rest() -> None:
    """On K/s² the feedforward is s²/K smoothed; a zero-order-hold equivalent keeps one of the two zeros
    at s = 0 (7 times too much gain at 0.3 rad/s), the bilinear one both."""
    pilot = synthetic.pursuit_model(ELEMENTS[2])
    w = np.array([0.3, 1.0])
    ratio = pilot.feedforward.discrete_frequency_response(w, DT) / pilot.feedforward.frequency_response(w)
    np.testing.assert_allclose(ratio, 1.0, atol=2e-3)


def test_pursuit_needs_a_target_and_an_invertible_element() -> None:
    with pytest.raises(ValueError, match="needs a target"):
        tracking.run_pursuit(synthetic.pursuit_model(ELEMENTS[1]), ELEMENTS[1], None, DISTURBANCE)
    non_minimum_phase = elements.from_lti(([-1.0, 2.0], [1.0, 3.0, 0.0]), DT)
    with pytest.raises(ValueError, match="right-half-plane zeros"):
        synthetic.pursuit_model(non_minimum_phase)
