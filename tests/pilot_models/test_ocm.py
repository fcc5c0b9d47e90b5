"""The optimal-control pilot model (pilot_models/ocm.py): the crossover law by identification, noise levels
from the closed loop it flies, its design lag, determinism, minimal realisation, bad input.

Crossover runs fly the standard disturbance (TU Delft multiples, 81.92 s) four times over (the same
signal with its multiples and measurement time ×4, so one Fourier transform over 327.68 s averages four
repetitions, as the TU Delft experiments average runs): the OCM's remnant near crossover is large (its
open loop stays within 1–3 dB of 0 dB from 2.5 to 6 rad/s on K/s²), and over one 81.92 s run the
identified ωc on K/s² scatters from 2.2 to 2.9 rad/s and τe from 0.36 to 0.47 s across seeds; over four
repetitions 2.38–2.67 rad/s and 0.42–0.49 s (seeds 3, 4, 5, 11, 12, 13).
"""

import dataclasses

import numpy as np
import pytest
from scipy import signal

from pilot_models import elements, forcing, identification, lti, ocm, tracking
from tests.pilot_models.test_identification_and_crossover import DISTURBANCE, DT, ELEMENTS, RANGES

REPEATS = 4
AVERAGED = forcing.sum_of_sines(
    tuple(REPEATS * n for n in forcing.DISTURBANCE_MULTIPLES),
    seed=1,
    measurement_time_s=REPEATS * forcing.MEASUREMENT_TIME_S,
)


def _crossover(pilot: ocm.OptimalControlPilot, element, disturbance, seed: int):
    run = tracking.run_compensatory(pilot, element, None, disturbance, seed=seed)
    ident = identification.identify_compensatory(
        run.error, run.control, run.element_input, run.output, None, disturbance
    )
    return identification.crossover(ident.open_loop), run


def test_the_averaged_forcing_is_the_standard_one_repeated() -> None:
    one = forcing.disturbance_forcing(seed=1)
    t = np.arange(round(forcing.MEASUREMENT_TIME_S / DT)) * DT
    np.testing.assert_allclose(AVERAGED(t + forcing.MEASUREMENT_TIME_S), one(t), rtol=0, atol=1e-12)
    np.testing.assert_array_equal(AVERAGED.phases_rad, one.phases_rad)


K_REASON = (
    "OCM on K: identified ωc 3.0 rad/s (4–6), τe 0.18 s (0.25–0.35), PM 65°. The optimal loop keeps a "
    "wide margin on K: over τ 0.15–0.2 s, TN 0.08–0.1 s, ρe −25/−20 dB, ρė −20/+10 dB, ρu −35 to −25 dB "
    "and the learnt forcing (as flown, 1/(0.8s+1)² or with a 10 s pole) its describing function has "
    "ωc·τe ≤ 0.71 rad (PM ≥ 46°) where the ranges need ≥ 1.0 rad, and still ≤ 0.74 rad (PM ≥ 45°) "
    "far outside them (ρu −50 to −20 dB, ρe −35 to −15 dB, TN 0.03–0.3 s, τ 0.1–0.4 s); less noise "
    "raises ωc and lowers τe. The shape's missing numerator was not it (3.0 vs 3.1 rad/s); a control "
    "weight, TN 0.15–0.2 s or τ 0.25–0.3 s lower τe or ωc, a rate threshold changes nothing. Only a sharp "
    "(McRuer's rectangular) spectrum takes the margin down (test_the_learnt_forcing_spectrum_sets_the_"
    "margin_on_K). Flying and having learnt McRuer's rectangular forcing (forcing.rectangular_forcing, "
    "ωi 1.5–4 rad/s) does not fix it: identified PM 27–52° but ωc follows ωi at ωc·τe ≤ 0.8 rad "
    "(2.5–2.8 rad/s at τe 0.29–0.31 s for ωi 1.5, 3.4–3.9 at 0.18–0.22 s for 2.5, 4.8–5.4 at "
    "0.11–0.14 s for 4), the ωc range or the τe range, never both (bench/bench_ocm_mcruer_forcing.py). "
    "A neuromuscular mode the pilot does not know of, after its control (described, multiplied in), "
    "takes K into the ranges only with less noise (−30/−35 dB, ωN 10 rad/s, ζN 0.5: 5.30 rad/s, τe "
    "0.27 s, PM 13°), and takes K/s and K/s² out of theirs (there PM −39° and −19°; at KBL's noise "
    "−6° and 2°, τe 0.35 and 0.56 s)"
)


@pytest.mark.parametrize(
    "element",
    [pytest.param(ELEMENTS[0], marks=pytest.mark.xfail(strict=True, reason=K_REASON)), *ELEMENTS[1:]],
    ids=lambda e: e.name,
)
def test_ocm_reproduces_the_crossover_law_by_identification(element) -> None:
    """KBL's parameters (τ 0.2 s, TN 0.1 s, −20/−25 dB; the K/s² error rate at −10 dB, a rate
    threshold), the model's own remnant; ranges of REFERENCES.md."""
    figures, _ = _crossover(ocm.optimal_control_model(element), element, AVERAGED, seed=3)
    print(element.name, figures)
    (w_lo, w_hi), (t_lo, t_hi) = RANGES[element.integrators]
    assert w_lo <= figures.omega_c_rad_s <= w_hi
    assert t_lo <= figures.tau_e_s <= t_hi
    assert figures.phase_margin_deg > 5.0


def _describing_crossover(pilot: ocm.OptimalControlPilot, element) -> identification.CrossoverFigures:
    w = np.logspace(-0.5, 1.3, 60)
    hol = pilot.discrete_frequency_response(w, DT) * element.discrete.frequency_response(w)
    return identification.crossover(identification.FrequencyResponse(w, hol))


def test_the_learnt_forcing_spectrum_sets_the_margin_on_K() -> None:
    """On K the OCM's margin comes from the forcing it has learnt: with the standard forcing's own shape
    (the default) or the smoother 1/(0.8s+1)² it crosses over at 3.0–3.1 rad/s with a 60–63° margin
    (τe 0.16 s); the shape's numerator moves ωc by 3 %. A sharp spectrum (Butterworth, 8th order at
    2 rad/s, a rectangular spectrum like McRuer's) leaves no forcing above its edge to reject, and the
    optimal loop takes the margin down to 32° (τe 0.25 s) at the same ωc. Describing functions, no noise
    in the run."""
    element = ELEMENTS[0]
    default, smooth, sharp = (
        _describing_crossover(ocm.optimal_control_model(element, forcing_model=model), element)
        for model in (ocm.FORCING_MODEL, ((1.0,), (0.64, 1.6, 1.0)), signal.butter(8, 2.0, analog=True))
    )
    assert default.omega_c_rad_s == pytest.approx(smooth.omega_c_rad_s, rel=0.06)
    assert min(default.phase_margin_deg, smooth.phase_margin_deg) > 55.0
    assert sharp.phase_margin_deg < 35.0
    assert sharp.tau_e_s > max(default.tau_e_s, smooth.tau_e_s) + 0.05


@pytest.mark.parametrize("bandwidth_rad_s", [1.5, 2.5, 4.0])
def test_on_mcruers_forcing_the_K_loop_meets_the_wc_range_or_the_tau_e_range_never_both(
    bandwidth_rad_s: float,
) -> None:
    """Having learnt McRuer's rectangular forcing (8th-order Butterworth at ωi, the shelf left out) the
    OCM on K has less margin than on the standard forcing (31–35° against 60–65°), but its crossover
    follows ωi at ωc·τe ≈ 0.8 rad (measured 2.56 rad/s · 0.308 s, 3.72 · 0.215, 5.23 · 0.146) where the
    ranges need ≥ 1.0 rad; flown and identified, bench/bench_ocm_mcruer_forcing.py. Describing
    functions, no noise in the run."""
    element = ELEMENTS[0]
    model = forcing.rectangular_forcing_model(bandwidth_rad_s, shelf=0.0)
    figures = _describing_crossover(ocm.optimal_control_model(element, forcing_model=model), element)
    (w_lo, w_hi), (t_lo, t_hi) = RANGES[0]
    assert 25.0 < figures.phase_margin_deg < 40.0
    assert figures.omega_c_rad_s * figures.tau_e_s < 0.85 < w_lo * t_lo
    assert not (w_lo <= figures.omega_c_rad_s <= w_hi and t_lo <= figures.tau_e_s <= t_hi)


def test_noise_levels_are_those_of_the_closed_loop_it_flies() -> None:
    """The design's closed-loop standard deviations of e, ė and u (delay line, Kalman filter, predictor
    and neuromotor lag in place, forcing modelled as shaped noise) against a real run with the standard
    sum-of-sines forcing and the model's own noises: within 15 % (the forcing's spectrum is
    |(1+0.1jω)²/(1+0.8jω)²| up to 17.3 rad/s as lines, the model's the same shape as a continuous
    spectrum rolled off there; one 81.92 s run). The observation and motor noise are π·ρ·σ² of those, per
    sample."""
    element = ELEMENTS[2]
    pilot = ocm.optimal_control_model(element)
    fd = forcing.disturbance_forcing(seed=1)
    run = tracking.run_compensatory(pilot, element, None, fd, seed=3)
    measured = np.array([np.std(run.error), np.std(np.diff(run.error)) / DT, np.std(run.control)])
    np.testing.assert_allclose(measured, pilot.closed_loop_std, rtol=0.15)
    e_std, rate_std, u_std = pilot.closed_loop_std
    rho = 10 ** (np.array([-20.0, ocm.RATE_NOISE_DB[2], -25.0]) / 10)
    expected = np.sqrt(np.pi * rho * np.array([e_std, rate_std, u_std]) ** 2 / DT)
    np.testing.assert_allclose([*pilot.observation_noise_std, pilot.motor_noise_std], expected, rtol=1e-9)
    # the remnant is the model's: most of the control's power is not at the forcing frequencies
    forced = np.abs(identification.fourier_at(run.control, fd.multiples)) ** 2
    share = 2 * forced.sum() / len(run.control) ** 2 / np.var(run.control)
    assert 0.02 < share < 0.5


def test_design_lag_and_exact_describing_function() -> None:
    """1/l_u is the TN asked for; ``discrete_frequency_response`` is what ``step`` computes (a noise-free
    run identified exactly at the forcing frequencies)."""
    element = ELEMENTS[1]
    pilot = ocm.optimal_control_model(element, neuromotor_lag_s=0.08)
    assert pilot.neuromotor_lag_s == pytest.approx(0.08, rel=1e-6)
    quiet = dataclasses.replace(pilot, noise=False)
    run = tracking.run_compensatory(quiet, element, None, DISTURBANCE, run_in_s=20.0)
    hp = identification.identify_compensatory(
        run.error, run.control, run.element_input, run.output, None, DISTURBANCE
    ).pilot
    np.testing.assert_allclose(hp.values, pilot.discrete_frequency_response(hp.omega_rad_s, DT), rtol=1e-4)


def test_same_seed_same_run_bit_for_bit() -> None:
    element = ELEMENTS[2]
    pilot = ocm.optimal_control_model(element)
    runs = [tracking.run_compensatory(pilot, element, None, DISTURBANCE, seed=s) for s in (9, 9, 10)]
    np.testing.assert_array_equal(runs[0].control, runs[1].control)
    assert not np.array_equal(runs[0].control, runs[2].control)


def test_hidden_modes_drop_out_of_the_internal_model() -> None:
    """K/s with an uncontrollable unstable mode (+0.5 1/s, seen in the output) and an unobservable one
    (driven by the input): the minimal realisation is K/s again, and the OCM designed on the padded
    element is the one designed on K/s (same describing function)."""
    a = np.diag([0.0, 0.5, -2.0])
    b = np.array([[1.5], [0.0], [1.0]])
    c = np.array([[1.0, 0.7, 0.0]])
    padded = signal.StateSpace(a, b, c, np.zeros((1, 1)))
    reduced = lti.minimal_realisation(padded)
    assert reduced.A.shape == (1, 1)
    w = np.array([0.3, 1.0, 3.0, 10.0])
    np.testing.assert_allclose(
        lti.continuous_response(reduced, w), lti.continuous_response(([1.5], [1, 0]), w), rtol=1e-9
    )
    plain, element = ELEMENTS[1], elements.from_lti(padded, DT, "padded")
    hp = ocm.optimal_control_model(element).discrete_frequency_response(w, DT)
    np.testing.assert_allclose(
        hp, ocm.optimal_control_model(plain).discrete_frequency_response(w, DT), rtol=1e-6
    )


def test_bad_input_is_refused_by_name() -> None:
    element = ELEMENTS[1]
    with pytest.raises(ValueError, match="at least one sample"):
        ocm.optimal_control_model(element, delay_s=0.001)
    with pytest.raises(ValueError, match="disturbance or target"):
        ocm.optimal_control_model(element, disturbance_std=0.0)
    with pytest.raises(ValueError, match="error-rate weight"):
        ocm.optimal_control_model(element, error_rate_weight_s2=-1.0)
    with pytest.raises(ValueError, match="neuromotor lag"):
        ocm.optimal_control_model(element, neuromotor_lag_s=0.0)
    for model in (((1.0, 0.0), (1.0, 1.0)), ((1.0,), (1.0, -1.0))):  # not strictly proper; unstable
        with pytest.raises(ValueError, match="forcing model"):
            ocm.optimal_control_model(element, forcing_model=model)
    with pytest.raises(ValueError, match="no fixed point"):
        ocm.optimal_control_model(ELEMENTS[2], observation_noise_db=-5.0, rate_noise_db=-5.0)
    pilot = ocm.optimal_control_model(element)
    with pytest.raises(ValueError, match="dt"):
        pilot.initial_state(0.02)
