"""Handling-qualities criteria on the Navion's short period, good and degraded, and PIO detection."""

import numpy as np
import pytest

from pilot_models import elements, forcing, handling_qualities, synthetic, tracking
from tests.pilot_models import navion

DELAY = navion.DEGRADED_DELAY_S


def test_the_navion_short_period_is_the_one_in_the_references() -> None:
    poles = np.roots(navion.GOOD[1])
    assert sorted(poles.imag)[-1] == pytest.approx(2.60, abs=0.01)
    assert min(poles.real) == pytest.approx(-2.49, abs=0.01)


def test_neal_smith_degraded_is_worse() -> None:
    """ωBW = 2.5 rad/s (the Navion is a light aeroplane; 3.5 is the fighter default)."""
    good = handling_qualities.neal_smith(navion.GOOD, bandwidth_rad_s=2.5)
    bad = handling_qualities.neal_smith(navion.DEGRADED, DELAY, bandwidth_rad_s=2.5)
    assert good.droop_db == pytest.approx(3.0, abs=1e-3)  # the pilot uses all the droop allowed
    assert good.level == 1 and bad.level == 3
    assert bad.resonant_peak_db > good.resonant_peak_db + 6
    assert good.cooper_harper == (1.0, 3.5)


def test_neal_smith_meets_its_own_conditions() -> None:
    r = handling_qualities.neal_smith(navion.GOOD, bandwidth_rad_s=2.5)
    s = 2.5j
    tf = np.polyval(navion.GOOD[0], s) / np.polyval(navion.GOOD[1], s)
    open_loop = r.gain * np.exp(-0.3 * s) * (r.lead_s * s + 1) / (r.lag_s * s + 1) * tf
    assert np.degrees(np.angle(open_loop / (1 + open_loop))) == pytest.approx(-90.0, abs=1e-4)
    assert np.degrees(np.angle((r.lead_s * s + 1) / (r.lag_s * s + 1))) == pytest.approx(r.compensation_deg)
    # the least peak over all lead/lags is below that of the centred one (1/√(Tp1 Tp2) = ωBW), the earlier
    # rule: 5.97 dB at 3.5 rad/s
    assert handling_qualities.neal_smith(navion.GOOD, bandwidth_rad_s=3.5).resonant_peak_db < 5.97


def test_bandwidth_and_phase_delay_degraded_is_worse() -> None:
    good = handling_qualities.bandwidth(navion.GOOD)
    bad = handling_qualities.bandwidth(navion.DEGRADED, DELAY)
    assert good.phase_delay_s == 0.0 and good.omega_180_rad_s is None
    assert good.level == 1 and bad.level == 3
    # τp of a pure delay added to a response that tends to −180° is close to that delay
    assert bad.phase_delay_s == pytest.approx(DELAY, abs=0.02)


def test_smith_geddes_degraded_is_worse() -> None:
    good = handling_qualities.smith_geddes(navion.GOOD)
    bad = handling_qualities.smith_geddes(navion.DEGRADED, DELAY)
    assert bad.level > good.level
    assert bad.average_cooper_harper > good.average_cooper_harper
    # slope of K/s is −6.02 dB/octave, so ωc = 6 − 0.24·6.02
    k_over_s = handling_qualities.smith_geddes(([1.0], [1.0, 0.0]))
    assert k_over_s.slope_db_per_octave == pytest.approx(-20 * np.log10(2), rel=1e-9)
    assert k_over_s.phase_deg == pytest.approx(-90.0, abs=1e-6)


DT = 0.01
T_S = 20.48
SMALL = forcing.sum_of_sines((3, 6, 12, 19, 26, 36, 51, 69, 86, 113), 1, std=0.01, measurement_time_s=T_S)


def _gain_pilot_on_degraded(rate_limit: float | None) -> tracking.TrackingRun:
    pilot = synthetic.LinearPilot("high-gain pilot", 1.0, 0.2, (1.0,), (1.0,))
    element = elements.from_lti(navion.DEGRADED, DT)
    return tracking.run_compensatory(pilot, element, None, SMALL, rate_limit_per_s=rate_limit)


def test_pio_category_one_and_two_are_found() -> None:
    """A high-gain pilot (gain 1, 0.2 s delay) on the degraded Navion with a 0.5/s actuator rate limit
    settles into a limit cycle: category II; the same oscillation without rate-limit flags: category I.
    With the aircraft's response given, its input is the rate-limited surface command."""
    limited = _gain_pilot_on_degraded(0.5)
    found = handling_qualities.detect_pio(DT, limited.control, limited.output, limited.rate_limited)
    assert found.category == "II"
    assert 2.0 < found.frequency_rad_s < 5.0
    assert abs(abs(found.phase_deg) - 180) < 40
    assert handling_qualities.detect_pio(DT, limited.control, limited.output).category == "I"
    with_aircraft = handling_qualities.detect_pio(
        DT, limited.control, limited.output, limited.rate_limited, aircraft=navion.DEGRADED,
        aircraft_input=limited.element_input,
    )  # fmt: skip
    assert with_aircraft.category == "II"


def test_a_divergent_pilot_aircraft_loop_is_a_category_one_pio() -> None:
    """Without the rate limit the same loop is unstable: its oscillation grows at 3.9 rad/s with θ lagging
    the stick by 132° only (the other 45° of the loop's 180° are the pilot's 0.2 s delay there), which the
    time-history tests' default ±40° about 180° misses: a limit of the phase rule. Given the aircraft the
    phase test widens to ±60°, R ≈ 1 passes and it is found; a
    tolerance asked for is kept (±40° misses it with the aircraft too)."""
    run = _gain_pilot_on_degraded(None)
    assert not handling_qualities.detect_pio(DT, run.control, run.output).detected
    found = handling_qualities.detect_pio(DT, run.control, run.output, aircraft=navion.DEGRADED)
    assert found.category == "I"
    assert 3.5 < found.frequency_rad_s < 4.5
    assert not handling_qualities.detect_pio(
        DT, run.control, run.output, phase_tolerance_deg=40.0, aircraft=navion.DEGRADED
    ).detected


def _crossover_pilot_rejecting(disturbance: forcing.SumOfSines) -> tracking.TrackingRun:
    element = elements.from_lti(navion.GOOD, DT)
    return tracking.run_compensatory(synthetic.crossover_model(element), element, None, disturbance)


# the test's disturbance set, and a broadband one (every bin from 3 to 150: 0.9–46 rad/s, like turbulence)
LINES = forcing.sum_of_sines((3, 6, 12, 19, 26, 36, 51, 69, 86, 113), 1, std=0.2, measurement_time_s=T_S)
BROADBAND = forcing.sum_of_sines(tuple(range(3, 151)), 4, std=0.2, measurement_time_s=T_S, phase_trials=20)


@pytest.mark.parametrize("disturbance", [LINES, BROADBAND], ids=["sum of sines", "broadband"])
def test_no_pio_while_rejecting_a_disturbance_once_the_detector_knows_the_aircraft(disturbance) -> None:
    """The crossover model on the good Navion, disturbance at the elevator: the response oscillates near
    the forcing's strong lines or the closed loop's resonance, y lags u by ≈ 170°, and the detector
    without the aircraft calls it a PIO; with the aircraft's θ/δe it finds the loop's phase margin there
    (45–90°) and does not."""
    run = _crossover_pilot_rejecting(disturbance)
    assert np.max(np.abs(run.output)) > np.radians(4.0)  # large enough to pass the amplitude test
    assert handling_qualities.detect_pio(DT, run.control, run.output).detected
    found = handling_qualities.detect_pio(DT, run.control, run.output, aircraft=navion.GOOD)
    assert not found.detected


def test_no_pio_in_a_benign_target_tracking_run() -> None:
    """The crossover model following a target with the good Navion."""
    element = elements.from_lti(navion.GOOD, DT)
    target = forcing.sum_of_sines((2, 7, 14, 21, 27, 37, 52, 70, 97, 115), 2, std=0.1, measurement_time_s=T_S)
    run = tracking.run_compensatory(synthetic.crossover_model(element), element, target, None)
    assert np.max(np.abs(run.output)) > np.radians(2.0)  # large enough to pass the amplitude test
    for aircraft in (None, navion.GOOD):
        assert not handling_qualities.detect_pio(DT, run.control, run.output, aircraft=aircraft).detected


def test_the_pio_frequency_is_the_peak_between_the_windows_bins() -> None:
    """A sustained oscillation at 2.9 rad/s, between the 8 s window's bins (2.36 and 3.14 rad/s), the
    response 180° behind the input: reported at its own frequency (within 0.03 rad/s, the refinement's
    grid is 0.039 rad/s), amplitude and phase, not the nearest bin's."""
    t = np.arange(0.0, 20.0, DT)
    omega = 2.9
    stick, theta = np.sin(omega * t), np.radians(3.0) * np.sin(omega * t - np.pi)
    found = handling_qualities.detect_pio(DT, stick, theta)
    assert found.category == "I"
    assert found.frequency_rad_s == pytest.approx(omega, abs=0.03)
    assert found.amplitude == pytest.approx(np.radians(3.0), rel=0.02)
    assert abs(abs(found.phase_deg) - 180.0) < 2.0


def test_the_loop_test_judges_only_the_windows_where_the_aircraft_is_linear() -> None:
    """A sustained oscillation at 2.9 rad/s, the response 180° behind the input, for 24 s. On an aircraft
    whose response explains it (1/s², −180° there: R = 1) the loop test passes in every window it
    judges; on one that does not (the Navion's θ/δe, −106°: ∠R = 74°) it fails them. Where ``linear``
    is False the windows are the time-history tests' alone: the PIO is found there, and
    ``loop_test_share`` says how much of it the loop test judged."""
    t = np.arange(0.0, 24.0, DT)
    omega = 2.9
    stick, theta = np.sin(omega * t), np.radians(3.0) * np.sin(omega * t - np.pi)
    explains = ((1.0,), (1.0, 0.0, 0.0))
    whole = handling_qualities.detect_pio(DT, stick, theta, aircraft=explains)
    assert whole.sustained_s == pytest.approx(24.0) and whole.loop_test_share == 1.0
    half = handling_qualities.detect_pio(DT, stick, theta, aircraft=explains, linear=t < 12.0)
    assert half.sustained_s == pytest.approx(24.0) and 0.2 < half.loop_test_share < 0.5
    assert not handling_qualities.detect_pio(DT, stick, theta, aircraft=navion.GOOD).detected
    later = handling_qualities.detect_pio(DT, stick, theta, aircraft=navion.GOOD, linear=t < 12.0)
    assert later.start_s == pytest.approx(6.0) and later.loop_test_share == 0.0
    with pytest.raises(ValueError, match="same length"):
        handling_qualities.detect_pio(DT, stick, theta, aircraft=explains, linear=t[:-1] < 12.0)
