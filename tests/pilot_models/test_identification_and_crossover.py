"""Identification from simulated runs, and the crossover law of the synthetic pilots shown by it.

Runs are 40.96 s (4096 samples at 100 Hz) with forcing at integer multiples of 2π/40.96 so the tests
stay short; bench/bench_pilot_models.py uses the full 81.92 s.
"""

import dataclasses

import numpy as np
import pytest

from pilot_models import elements, forcing, identification, synthetic, tracking
from tests.pilot_models import navion

DT = 0.01
T_S = 40.96
DISTURBANCE = forcing.sum_of_sines((3, 6, 12, 19, 26, 36, 51, 69, 86, 113), seed=1, measurement_time_s=T_S)
TARGET = forcing.sum_of_sines((2, 7, 14, 21, 27, 37, 52, 70, 97, 115), seed=2, measurement_time_s=T_S)
KNOWN = synthetic.LinearPilot("known", 2.0, 0.12, (0.5, 1.0), (0.1, 1.0))


def _identify(
    run: tracking.TrackingRun, target=None, disturbance=DISTURBANCE
) -> identification.Identification:
    return identification.identify_compensatory(
        run.error, run.control, run.element_input, run.output, target, disturbance
    )


def test_identification_recovers_a_known_linear_pilot_exactly_without_noise() -> None:
    element = elements.integrator(1.0, DT)
    run = tracking.run_compensatory(KNOWN, element, TARGET, DISTURBANCE, run_in_s=20.0)
    ident = _identify(run, TARGET, DISTURBANCE)
    expected = KNOWN.discrete_frequency_response(ident.pilot.omega_rad_s, DT)
    np.testing.assert_allclose(ident.pilot.values, expected, rtol=1e-6)
    # open loop = pilot × element as discretised (ZOH integrator: exact at the samples)
    hol = expected * element.discrete.frequency_response(ident.open_loop.omega_rad_s)
    np.testing.assert_allclose(ident.open_loop.values, hol, rtol=1e-6)


def test_identification_with_remnant_is_within_tolerance() -> None:
    """Remnant of 0.005 (error units, 10 rad/s wide; ≈1 % of the error's std): within 5 % in magnitude
    and 3° in phase at the disturbance frequencies below 4.5 rad/s. Near and above crossover the loop
    suppresses the forced error, so the remnant's share of E grows (34 % error at 5.5 rad/s with a
    remnant of 0.02): identification there needs longer or averaged runs."""
    noisy = synthetic.LinearPilot("known", 2.0, 0.12, (0.5, 1.0), (0.1, 1.0), remnant_std=0.005)
    run = tracking.run_compensatory(noisy, elements.integrator(1.0, DT), None, DISTURBANCE, seed=5)
    ident = _identify(run)
    low = ident.pilot.omega_rad_s < 4.5
    expected = KNOWN.discrete_frequency_response(ident.pilot.omega_rad_s, DT)[low]
    ratio = ident.pilot.values[low] / expected
    assert np.max(np.abs(np.abs(ratio) - 1)) < 0.05
    assert np.max(np.abs(np.degrees(np.angle(ratio)))) < 3.0
    assert np.max(np.abs(np.abs(ratio) - 1)) > 1e-4  # the remnant is really there


def test_crossover_of_an_analytic_open_loop() -> None:
    w = np.linspace(0.5, 10, 40)
    hol = identification.FrequencyResponse(w, 3.0 * np.exp(-1j * w * 0.25) / (1j * w))
    figures = identification.crossover(hol)
    assert figures.omega_c_rad_s == pytest.approx(3.0, rel=2e-3)
    assert figures.tau_e_s == pytest.approx(0.25, rel=1e-9)
    assert figures.phase_margin_deg == pytest.approx(90 - np.degrees(3.0 * 0.25), abs=0.2)


def test_a_loop_passing_1_twice_crosses_over_at_the_first_or_the_nearest() -> None:
    """3 e^(−0.25 s)/s times a dip to 0.15 of it at 0.7 rad/s (0.1 wide in ln ω) that takes |Hol| below 1
    there, as an aircraft's flat pitch attitude may: the first crossover is in the dip, the one near 3
    rad/s the pilot's."""
    w = np.geomspace(0.2, 10, 400)
    dip = 1.0 - 0.85 * np.exp(-(((np.log(w) - np.log(0.7)) / 0.1) ** 2))
    hol = identification.FrequencyResponse(w, dip * 3.0 * np.exp(-1j * w * 0.25) / (1j * w))
    first, near = identification.crossover(hol), identification.crossover(hol, near_rad_s=2.0)
    assert 0.5 < first.omega_c_rad_s < 0.7
    assert near.omega_c_rad_s == pytest.approx(3.0, rel=1e-3)
    assert near.phase_margin_deg == pytest.approx(90 - np.degrees(3.0 * 0.25), abs=0.05)


# ωc (rad/s) and τe (s) ranges of REFERENCES.md by element (K, K/s, K/s²); τe "≈ 0.3" for K read ±0.05.
RANGES = {0: ((4.0, 6.0), (0.25, 0.35)), 1: ((3.5, 5.0), (0.20, 0.35)), 2: ((2.0, 3.5), (0.40, 0.50))}
ELEMENTS = [elements.gain(2.0, DT), elements.integrator(1.5, DT), elements.double_integrator(3.0, DT)]


@pytest.mark.parametrize("model", [synthetic.crossover_model, synthetic.precision_model])
@pytest.mark.parametrize("element", ELEMENTS, ids=lambda e: e.name)
def test_linear_pilot_models_reproduce_the_crossover_law(model, element) -> None:
    pilot = model(element, remnant_std=0.02)
    run = tracking.run_compensatory(pilot, element, None, DISTURBANCE, seed=11)
    figures = identification.crossover(_identify(run).open_loop)
    (w_lo, w_hi), (t_lo, t_hi) = RANGES[element.integrators]
    assert w_lo <= figures.omega_c_rad_s <= w_hi
    assert t_lo <= figures.tau_e_s <= t_hi
    assert figures.phase_margin_deg > 5.0


@pytest.mark.parametrize("element", ELEMENTS, ids=lambda e: e.name)
def test_structural_model_reproduces_the_crossover_law(element) -> None:
    """Ke is set for ωc (4.3, 4.0 and Hess's 2 rad/s); the phase margin and τe come out of τ0 = 0.15 s, the
    neuromuscular mode and the equalisation, and are read from the identified open loop."""
    run = tracking.run_compensatory(
        synthetic.structural_model(element, 0.02), element, None, DISTURBANCE, seed=3
    )
    figures = identification.crossover(_identify(run).open_loop)
    (w_lo, w_hi), (t_lo, t_hi) = RANGES[element.integrators]
    assert w_lo <= figures.omega_c_rad_s <= w_hi
    assert t_lo <= figures.tau_e_s <= t_hi
    assert figures.phase_margin_deg > 10.0


def test_structural_model_lowers_its_crossover_on_an_aircraft_with_more_lag() -> None:
    """θ/δe of the Navion's short period is K/s-like but has −193° at the rule's 4 rad/s with the model's
    delay and neuromuscular mode: the model comes down to its class's margins (2.74 rad/s, 30°, 2.5 dB;
    none of its leads crosses over higher with the law's gain margin) and its loop is stable (it
    diverged before); identified: ωc below 4 rad/s, a positive phase margin."""
    element = elements.from_lti(navion.GOOD, DT)
    run = tracking.run_compensatory(
        synthetic.structural_model(element, 0.02), element, None, DISTURBANCE, seed=3
    )
    figures = identification.crossover(_identify(run).open_loop)
    assert 2.5 < figures.omega_c_rad_s < 3.8
    assert figures.phase_margin_deg > 5.0
    assert np.max(np.abs(run.output)) < 10 * np.std(run.disturbance)


def test_structural_model_makes_lead_on_a_k_over_s_element_with_more_lag() -> None:
    """K/(s(s/2.5+1)): K/s with 58° more lag at the rule's 4 rad/s. Its margins alone bring the structural
    pilot down to 1.87 rad/s (τe 0.61 s identified); with a proprioceptive lead (zero 8, pole 16 rad/s) it
    crosses over at 2.93 rad/s with 24° of phase margin and the law's 3.25 dB of gain margin (identified:
    2.95 rad/s, 23°, τe 0.37 s), its loop stable."""
    element = dataclasses.replace(elements.from_lti(([2.5], [0.4, 1.0, 0.0]), DT, "lagged"), integrators=1)
    pilot = synthetic.structural_model(element, 0.02)
    assert pilot.feedback_gain > 0.0  # the lead's pole above its zero
    assert synthetic.loop_gain_margin_db(pilot, element) >= synthetic.law_gain_margin_db(1) - 0.01
    run = tracking.run_compensatory(pilot, element, None, DISTURBANCE, seed=3)
    figures = identification.crossover(_identify(run).open_loop)
    assert figures.omega_c_rad_s > 2.5
    assert figures.tau_e_s < 0.45
    assert figures.phase_margin_deg > 15.0
    assert np.max(np.abs(run.output)) < 10 * np.std(run.disturbance)


def test_precision_model_adds_lead_on_an_aircraft_with_more_lag() -> None:
    """The Navion's θ/δe is K/s-like but has −124° at the rule's 4 rad/s: with the precision model's lags
    the rule asked for a negative delay (refused before); the pilot adds lead (TL 0.13 s here) to keep
    τ = 0.1 s, and the identified loop meets the K/s ranges (measured: 3.98 rad/s, PM 26°, τe 0.29 s)."""
    element = elements.from_lti(navion.GOOD, DT)
    pilot = synthetic.precision_model(element, 0.02)
    assert pilot.delay_s == pytest.approx(synthetic.MIN_PILOT_DELAY_S)
    assert 0.05 < pilot.num[0] / pilot.num[1] < 0.3  # the lead TL (s)
    run = tracking.run_compensatory(pilot, element, None, DISTURBANCE, seed=11)
    figures = identification.crossover(_identify(run).open_loop)
    (w_lo, w_hi), (t_lo, t_hi) = RANGES[1]
    assert w_lo <= figures.omega_c_rad_s <= w_hi
    assert t_lo <= figures.tau_e_s <= t_hi
    assert figures.phase_margin_deg > 10.0


def test_a_loop_with_more_than_180_degrees_of_lag_gets_lead_not_a_long_delay() -> None:
    """K/(s(s/2.5+1)) is K/s with 58° more lag at the rule's 4 rad/s; with the precision model's lags the
    loop has −180.4° there. Read as a plain angle (+179.6°) that asked for a pure delay of 1.45 s; the
    phase taken against the law's integrator asks for lead (51°) and the least delay, and the identified
    loop meets the K/s ranges."""
    element = dataclasses.replace(elements.from_lti(([2.5], [0.4, 1.0, 0.0]), DT, "lagged"), integrators=1)
    pilot = synthetic.precision_model(element, 0.02)
    assert pilot.delay_s == pytest.approx(synthetic.MIN_PILOT_DELAY_S)
    assert 0.25 < pilot.num[0] / pilot.num[1] < 0.45  # TL = tan(51°)/4 rad/s = 0.31 s
    figures = identification.crossover(
        _identify(tracking.run_compensatory(pilot, element, None, DISTURBANCE, seed=11)).open_loop
    )
    (w_lo, w_hi), (t_lo, t_hi) = RANGES[1]
    assert w_lo <= figures.omega_c_rad_s <= w_hi and t_lo <= figures.tau_e_s <= t_hi
    assert figures.phase_margin_deg > 10.0


def test_an_element_with_more_lead_than_its_class_gets_a_lag_not_a_long_delay() -> None:
    """K(s/2+1)/(s(s/20+1)) taken as K/s has 52° of lead at 4 rad/s: the law would leave the crossover
    model a 0.40 s pure delay; the pilot adds a lag instead (McRuer: less lead, or lag, where the element
    has more lead than its class) to keep at most ``MAX_PILOT_DELAY_S``, and the loop has the law's
    phase at ωc (−90° − ωc·τe). Its phase then falls fast (the 0.35 s delay): at the law's gain the
    gain margin was 0.9 dB against the model's 4.1 dB on K/s itself and the law's own 3.25 dB, so the
    pilot lowers its gain to keep the lesser (|Yp·Yc(jωc)| = 0.77), and crosses over lower."""
    element = dataclasses.replace(elements.from_lti(([0.5, 1.0], [0.05, 1.0, 0.0]), DT, "led"), integrators=1)
    pilot = synthetic.crossover_model(element)
    assert pilot.delay_s == pytest.approx(synthetic.MAX_PILOT_DELAY_S)
    assert len(pilot.den) == 3 and len(pilot.num) == 1  # 1/((TI s+1)(TN s+1))
    omega_c, tau_e = synthetic.CROSSOVER_RULES[1]
    loop = (pilot.frequency_response(np.array([omega_c])) * element.frequency_response(np.array([omega_c])))[
        0
    ]
    assert np.angle(loop) == pytest.approx(-np.pi / 2 - omega_c * tau_e)
    pure = synthetic.class_element(element)
    assert synthetic.loop_gain_margin_db(synthetic.crossover_model(pure), pure) == pytest.approx(4.1, abs=0.1)
    law = synthetic.law_gain_margin_db(1)
    assert law == pytest.approx(20 * np.log10(np.pi / (2 * omega_c * tau_e))) == pytest.approx(3.25, abs=0.01)
    assert synthetic.loop_gain_margin_db(pilot, element) == pytest.approx(law, abs=1e-6)
    assert 0.7 < abs(loop) < 0.85


def test_structural_model_refuses_an_element_its_rule_cannot_close() -> None:
    """The F-16's short-term θ/δe (``flightloop hq f16 --json``, rounded): K/s below its short period
    (2.5 rad/s, ζ 0.45), K/s² in the crossover band; the K/s² lead then leaves |Yp·Yc| above 1 again at
    4 rad/s with −175° of phase, an unstable loop, so the model refuses it by name."""
    f16 = elements.from_lti(
        ([205.0, 367.4, 162.4], [1.0, 23.46, 74.37, 178.38, 126.47, 0.0]), DT, "F-16 θ/δe"
    )
    assert f16.integrators == 2
    with pytest.raises(ValueError, match="unstable loop on F-16"):
        synthetic.structural_model(f16)


def test_same_seed_same_run_bit_for_bit() -> None:
    element = ELEMENTS[2]
    runs = [
        tracking.run_compensatory(
            synthetic.precision_model(element, 0.05), element, None, DISTURBANCE, seed=s
        )
        for s in (9, 9, 10)
    ]
    np.testing.assert_array_equal(runs[0].control, runs[1].control)
    assert not np.array_equal(runs[0].control, runs[2].control)


def test_a_pilot_state_refuses_another_time_step() -> None:
    state = KNOWN.initial_state(0.01)
    with pytest.raises(ValueError, match="dt"):
        KNOWN.step(state, 0.0, 0.02)


def test_an_element_between_classes_takes_the_rule_that_fits_it() -> None:
    """K/(s(s/3+1)), a gain slope of 1.52 over 2–5 rad/s: rounded it is K/s², whose rule (lead a decade
    below crossover) left it a 0.62 s pure delay and flew a loop with 8° of phase margin (measured:
    ωc 2.93 rad/s, τe 0.52 s), now less lead for the most delay, 0.35 s; ``crossover_class`` takes it
    as K/s with McRuer's lead (τ 0.1 s), and the
    identified loop is the crossover law's for K/s (4.01 rad/s, τe 0.23 s, 27°). Elements of a whole
    class keep it."""
    between = elements.from_lti(([3.0], [1 / 3, 1.0, 0.0]), DT, "between")
    assert between.integrators == 2 and 1.5 < elements.gain_slope(between.continuous) < 1.55
    chosen = synthetic.crossover_class(between)
    assert chosen.integrators == 1
    as_rounded = synthetic.crossover_model(between)
    assert as_rounded.delay_s == pytest.approx(synthetic.MAX_PILOT_DELAY_S)
    assert 0.2 < as_rounded.num[0] / as_rounded.num[1] < 0.5  # the K/s² lead TL, 3.6 s unadjusted
    pilot = synthetic.crossover_model(chosen, remnant_std=0.02)
    assert pilot.delay_s == pytest.approx(synthetic.MIN_PILOT_DELAY_S) and len(pilot.num) == 2
    figures = identification.crossover(
        _identify(tracking.run_compensatory(pilot, chosen, None, DISTURBANCE, seed=11)).open_loop
    )
    (w_lo, w_hi), (t_lo, t_hi) = RANGES[1]
    assert w_lo <= figures.omega_c_rad_s <= w_hi and t_lo <= figures.tau_e_s <= t_hi
    assert figures.phase_margin_deg > 15.0
    for element in ELEMENTS:
        assert synthetic.crossover_class(element).integrators == element.integrators
