"""The multimodal pilot (pilot_models/multimodal.py): its reduction to the visual-only pilot, its seeding,
its adaptation rule against the crossover law, the identified loop against the model's own, bad input.

Runs are 40.96 s at 100 Hz (forcing at multiples of 2π/40.96) so the tests stay short.
"""

import dataclasses
import itertools

import numpy as np
import pytest

from pilot_models import elements, forcing, identification, lti, multimodal, synthetic

DT = 0.01
T_S = 40.96
DISTURBANCE = forcing.sum_of_sines(
    (3, 6, 12, 19, 26, 36, 51, 69, 86, 113), seed=1, std=0.05, measurement_time_s=T_S
)
ELEMENT = elements.double_integrator(4.0, DT)
REMNANT = np.radians(0.2)


def _fly(pilot: multimodal.MultimodalPilot, platform, seed: int = 0):
    return multimodal.run_with_motion(pilot, ELEMENT, DISTURBANCE, platform, seed=seed)


def _crossover(run) -> identification.CrossoverFigures:
    ident = identification.identify_compensatory(
        run.error, run.control, run.element_input, run.output, None, DISTURBANCE
    )
    return identification.crossover(ident.open_loop)


def test_with_the_platform_still_it_is_its_visual_path_exactly() -> None:
    """A pilot with a vestibular gain (the one-to-one rule's) fed zero motion gives, sample for sample and
    bit for bit, what its visual path (a LinearPilot) gives alone with the same seed."""
    pilot = multimodal.multimodal_model(ELEMENT, multimodal.one_to_one, REMNANT)
    assert pilot.motion_gain > 0.5
    state = pilot.initial_state(DT, seed=7)
    visual = pilot.visual.initial_state(DT, seed=7)
    errors = np.random.default_rng(3).normal(0.0, 0.05, 3000)
    both = [pilot.step(state, e, 0.0, DT) for e in errors]
    alone = [pilot.visual.step(visual, e, DT) for e in errors]
    assert both == alone
    assert np.std(both) > 0.01


def test_without_motion_the_rule_is_the_crossover_law() -> None:
    """No motion: Km = 0 and the identified disturbance loop crosses over at the crossover law's ωc for
    K/s² (2.75 rad/s) with its phase margin 90° − ωc·τe = 19.1° less the one sample the sampled loop adds
    (the pilot's output is held for the element, ZOH: 1.6° at ωc). Tolerances: 0.05 rad/s and 1°, the
    interpolation between the forcing lines (0.7° on the continuous loop); no remnant."""
    pilot = multimodal.multimodal_model(ELEMENT, multimodal.no_motion)
    assert pilot.motion_gain == 0.0
    run, felt = _fly(pilot, lambda rate: 0.0)
    assert not felt.any()
    figures = _crossover(run)
    omega_c, tau_e = synthetic.CROSSOVER_RULES[2]
    assert figures.omega_c_rad_s == pytest.approx(omega_c, abs=0.05)
    assert figures.phase_margin_deg == pytest.approx(np.degrees(np.pi / 2 - omega_c * (tau_e + DT)), abs=1.0)


def test_same_seed_same_run_other_seed_other_remnant() -> None:
    pilot = multimodal.multimodal_model(ELEMENT, multimodal.one_to_one, REMNANT)
    first, felt_first = _fly(pilot, lambda rate: rate, seed=4)
    again, felt_again = _fly(pilot, lambda rate: rate, seed=4)
    other, _ = _fly(pilot, lambda rate: rate, seed=5)
    assert np.array_equal(first.control, again.control) and np.array_equal(felt_first, felt_again)
    assert not np.array_equal(first.control, other.control)
    assert np.max(np.abs(first.control - other.control)) < 0.5 * np.max(np.abs(first.control))


def test_identified_loop_with_one_to_one_motion_is_the_models_own() -> None:
    """Without remnant the disturbance loop identified from a one-to-one run is the model's continuous
    Hol = (Hpv − Hpm·jω)·Hc one sample later (the held output, as without motion) within 2 % up to
    8 rad/s; the phase lags that by no more than the felt rate's backward difference (half a sample on
    the vestibular path, 2.2° at 7.8 rad/s), ± 0.3° for the discretised filters."""
    pilot = multimodal.multimodal_model(ELEMENT, multimodal.one_to_one)
    run, _ = _fly(pilot, lambda rate: rate)
    ident = identification.identify_compensatory(
        run.error, run.control, run.element_input, run.output, None, DISTURBANCE
    )
    w = ident.open_loop.omega_rad_s
    low = w < 8.0
    model = pilot.open_loop(ELEMENT, multimodal.one_to_one, w[low]) * np.exp(-1j * w[low] * DT)
    ratio = ident.open_loop.values[low] / model
    assert np.max(np.abs(np.abs(ratio) - 1)) < 0.02
    lag = -np.degrees(np.angle(ratio))
    assert np.all(lag > -0.3) and np.all(lag < np.degrees(w[low] * DT / 2) + 0.3)
    assert lag[-1] > 0.5  # the backward difference is really there


def test_one_to_one_motion_raises_the_crossover_and_drops_the_visual_lead() -> None:
    """The rule's prediction on 4/s² with the default delays (τv 0.25 s, τm 0.15 s): ωc from 2.75 to
    3.09 rad/s at the same phase margin, the visual lead gone; the runs identify the same within
    0.1 rad/s. (The recalled rise with motion is 0.5–1 rad/s: this model gives less with these delays;
    bench/bench_multimodal.py prints how it depends on τv and τm.)"""
    visual = multimodal.multimodal_model(ELEMENT, multimodal.no_motion, REMNANT)
    moving = multimodal.multimodal_model(ELEMENT, multimodal.one_to_one, REMNANT)
    assert visual.visual_lead_s == pytest.approx(0.794, abs=1e-3) and moving.visual_lead_s == 0.0
    still = _crossover(_fly(visual, lambda rate: 0.0)[0]).omega_c_rad_s
    felt = _crossover(_fly(moving, lambda rate: rate)[0]).omega_c_rad_s
    assert felt - still == pytest.approx(3.09 - 2.75, abs=0.1)
    assert felt - still > 0.2


def test_bad_input_is_named() -> None:
    pilot = multimodal.multimodal_model(ELEMENT, multimodal.one_to_one)
    state = pilot.initial_state(DT)
    with pytest.raises(ValueError, match="motion rate must be finite"):
        pilot.step(state, 0.0, float("nan"), DT)
    with pytest.raises(ValueError, match="made for dt"):
        pilot.step(state, 0.0, 0.0, 2 * DT)
    with pytest.raises(ValueError, match="motion gain"):
        dataclasses.replace(pilot, motion_gain=-1.0)
    with pytest.raises(ValueError, match="equalisation"):
        multimodal.multimodal_model(elements.gain(2.0, DT))


def test_a_cue_that_opposes_the_motion_is_ignored_and_a_weak_one_used() -> None:
    """The rule's weight on the motion: a platform rolling against the aircraft (M = −0.5) has fidelity
    0, so the pilot is the no-motion pilot exactly (Km 0, the same visual path); half of one-to-one
    motion in phase is used (Km > 0, keeping its visual lead: the least error) and crosses over between
    no motion and one-to-one."""
    still = multimodal.multimodal_model(ELEMENT, multimodal.no_motion, REMNANT)
    against = multimodal.multimodal_model(ELEMENT, lambda w: np.full(np.shape(w), -0.5 + 0j), REMNANT)
    assert against.motion_gain == 0.0 and against.visual == still.visual

    def half(w: np.ndarray) -> np.ndarray:
        return np.full(np.shape(w), 0.5 + 0j)

    partly = multimodal.multimodal_model(ELEMENT, half, REMNANT)
    full = multimodal.multimodal_model(ELEMENT, multimodal.one_to_one, REMNANT)
    assert partly.motion_gain > 0 and full.visual_lead_s < partly.visual_lead_s <= still.visual_lead_s
    w = np.logspace(-1, 1.5, 800)

    def crossover(pilot, motion) -> float:
        loop = identification.FrequencyResponse(w, pilot.open_loop(ELEMENT, motion, w))
        return identification.crossover(loop).omega_c_rad_s

    assert (
        crossover(still, multimodal.no_motion)
        < crossover(partly, half)
        < crossover(full, multimodal.one_to_one)
    )


def test_motion_fidelity_is_one_less_the_cues_distance_from_one_to_one() -> None:
    assert multimodal.motion_fidelity(1.0 + 0j) == 1.0
    assert multimodal.motion_fidelity(0.5 + 0j) == pytest.approx(0.5)
    assert multimodal.motion_fidelity(-0.5 + 0j) == 0.0
    assert multimodal.motion_fidelity(np.exp(1j * np.pi / 3)) == pytest.approx(0.0, abs=1e-12)
    assert multimodal.motion_fidelity(np.exp(1j * np.pi / 6)) == pytest.approx(1 - 2 * np.sin(np.pi / 12))


def test_a_cue_counts_no_more_than_its_size_whatever_its_phase() -> None:
    """A cue of half the rate leading it by 45° (a washout's high-pass) or lagging it by 45° (a tilt)
    lets the pilot cross over no higher than the same cue in phase: the rule adapts on its size and
    checks the margins with its phase, so a lead is not exploited and a lag is not ignored."""
    w = np.logspace(-1, 1.5, 800)

    def crossover(motion) -> float:
        pilot = multimodal.multimodal_model(ELEMENT, motion, REMNANT)
        return identification.crossover(
            identification.FrequencyResponse(w, pilot.open_loop(ELEMENT, motion, w))
        ).omega_c_rad_s

    def cue(phase_deg: float):
        return lambda omega: np.full(np.shape(omega), 0.5 * np.exp(1j * np.radians(phase_deg)))

    in_phase = crossover(cue(0.0))
    assert in_phase > crossover(multimodal.no_motion) + 0.05
    assert crossover(cue(45.0)) <= in_phase + 1e-9 and crossover(cue(-45.0)) <= in_phase + 1e-9


@pytest.mark.parametrize("threshold", [0.5, 2.0, 4.0])
def test_the_dead_zones_describing_function_and_distortion_are_those_of_gaussian_samples(threshold) -> None:
    """N = erfc(δ/(√2σ)) and the uncorrelated share (E[f²] − N²σ²)/σ² against 400 000 Gaussian samples of
    σ = 2 through the dead zone the pilot's step applies (tolerance 0.01: the sample means scatter by
    ≈ 0.003)."""
    x = np.random.default_rng(5).normal(0.0, 2.0, 400_000)
    f = np.array([multimodal._dead_zone(v, threshold) for v in x])
    gain = np.mean(x * f) / np.mean(x**2)
    assert multimodal.dead_zone_gain(threshold, 2.0) == pytest.approx(gain, abs=0.01)
    distortion = (np.mean(f**2) - gain**2 * np.mean(x**2)) / np.mean(x**2)
    assert multimodal.dead_zone_distortion(threshold, 2.0) == pytest.approx(distortion, abs=0.01)
    assert multimodal.dead_zone_gain(0.0, 2.0) == 1.0 and multimodal.dead_zone_gain(threshold, 0.0) == 0.0


THRESHOLD = np.radians(3.0)  # the roll threshold of REFERENCES.md [recalled]


@pytest.fixture(scope="module")
def felt_through_the_threshold() -> multimodal.MultimodalPilot:
    return multimodal.multimodal_model(
        ELEMENT, multimodal.one_to_one, REMNANT, rate_threshold_radps=THRESHOLD, disturbance=DISTURBANCE
    )


def test_a_rate_under_the_threshold_is_not_felt(felt_through_the_threshold) -> None:
    """A platform rolling at 0.9 of the threshold (a 2 rad/s sine) leaves the pilot its visual path bit
    for bit; at three times the threshold it feels it."""
    pilot = felt_through_the_threshold
    assert pilot.motion_gain > 0
    t = np.arange(2000) * DT
    errors = np.random.default_rng(3).normal(0.0, 0.05, len(t))
    for share, felt in ((0.9, False), (3.0, True)):
        rates = share * THRESHOLD * np.sin(2.0 * t)
        state, visual = pilot.initial_state(DT, seed=7), pilot.visual.initial_state(DT, seed=7)
        both = [pilot.step(state, e, r, DT) for e, r in zip(errors, rates, strict=True)]
        alone = [pilot.visual.step(visual, e, DT) for e in errors]
        assert (both != alone) is felt


def test_the_threshold_design_is_the_describing_function_of_its_run(felt_through_the_threshold) -> None:
    """With the 3°/s roll threshold on the standard task (one-to-one motion, 3.4°/s of perceived rate
    RMS) the pilot is designed at the dead zone's describing-function gain its own loop leaves (N 0.385,
    a fixed point: felt 38 % of the time); flown, the dead zone's gain measured on the canals' output in
    the run is that N within 0.03, the perceived RMS the predicted within 10 % (the remnant's share is
    not predicted), and the identified crossover the rule's within 0.1 rad/s. Measured: N 0.387 flown;
    perceived 3.40°/s predicted, 3.55 flown; ωc 2.98 rad/s (rule), 2.95 (identified)."""
    pilot = felt_through_the_threshold
    run, felt = _fly(pilot, lambda rate: rate, seed=2)
    canal = lti.discretise(pilot.canal, DT, "bilinear")
    x, perceived = canal.initial_state(), []
    for rate in felt:
        perceived.append(canal.output(x, rate))
        x = canal.advance(x, rate)
    perceived = np.array(perceived)
    dead = np.array([multimodal._dead_zone(v, pilot.perceived_threshold_radps) for v in perceived])
    assert np.mean(perceived * dead) / np.mean(perceived**2) == pytest.approx(pilot.threshold_gain, abs=0.03)
    predicted = multimodal.perceived_rate_std(pilot, ELEMENT, multimodal.one_to_one, DISTURBANCE)
    assert np.sqrt(np.mean(perceived**2)) == pytest.approx(predicted, rel=0.1)
    w = np.logspace(-1, 1.5, 800)
    rule = identification.crossover(
        identification.FrequencyResponse(w, pilot.open_loop(ELEMENT, multimodal.one_to_one, w))
    )
    assert _crossover(run).omega_c_rad_s == pytest.approx(rule.omega_c_rad_s, abs=0.1)


def test_a_higher_threshold_leaves_less_of_the_motions_benefit() -> None:
    """One-to-one motion on the standard task (3.2°/s of perceived rate RMS with no threshold): the rule's
    crossover falls as the threshold rises (0, 1, 3, 10°/s: measured 3.09, 3.09, 2.98, 2.75 rad/s), the
    pilot making up for the dead zone's gain N by 1/N on what it feels while the distortion that adds
    costs less than the cue gives; with no threshold it is the pilot without one exactly; at 10°/s it
    would feel the motion less than a quarter of the time and drops it: the no-motion pilot."""
    w = np.logspace(-1, 1.5, 800)

    def pilot(threshold_deg_s: float) -> multimodal.MultimodalPilot:
        return multimodal.multimodal_model(
            ELEMENT, multimodal.one_to_one, REMNANT, rate_threshold_radps=np.radians(threshold_deg_s),
            disturbance=DISTURBANCE,
        )  # fmt: skip

    def crossover(p: multimodal.MultimodalPilot) -> float:
        return identification.crossover(
            identification.FrequencyResponse(w, p.open_loop(ELEMENT, multimodal.one_to_one, w))
        ).omega_c_rad_s

    pilots = [pilot(t) for t in (0.0, 1.0, 3.0, 10.0)]
    assert pilots[0] == multimodal.multimodal_model(
        ELEMENT, multimodal.one_to_one, REMNANT, disturbance=DISTURBANCE
    )
    figures = [crossover(p) for p in pilots]
    assert all(a >= b - 1e-9 for a, b in itertools.pairwise(figures))
    assert figures[0] > figures[2] + 0.05 > figures[3] + 0.15
    still = multimodal.multimodal_model(ELEMENT, multimodal.no_motion, REMNANT)
    assert pilots[3].motion_gain == 0.0 and pilots[3].visual == still.visual
    assert 0.25 < pilots[2].threshold_gain < pilots[1].threshold_gain < 1.0


def test_a_threshold_needs_the_tasks_disturbance_and_a_sound_value() -> None:
    with pytest.raises(ValueError, match="threshold needs the task's disturbance"):
        multimodal.multimodal_model(ELEMENT, multimodal.one_to_one, rate_threshold_radps=THRESHOLD)
    for bad in (-0.01, float("nan")):
        with pytest.raises(ValueError, match="rate threshold must be ≥ 0"):
            multimodal.multimodal_model(
                ELEMENT, multimodal.one_to_one, rate_threshold_radps=bad, disturbance=DISTURBANCE
            )
    with pytest.raises(ValueError, match="dead zone"):
        multimodal.dead_zone_gain(THRESHOLD, float("inf"))


@pytest.mark.parametrize(("std", "threshold_deg_s"), [(0.05, 1.0), (0.05, 3.0), (0.1, 3.0), (0.2, 3.0)])
def test_a_large_gust_felt_whole_leaves_the_loop_stable(std: float, threshold_deg_s: float) -> None:
    """The pilot makes up for the dead zone's gain N by 1/N on what it feels: right at the designed RMS,
    but a gust far above the threshold is felt whole (the dead zone's gain → 1) and puts 1/N of the
    designed motion feedback in the loop. That loop too is stable with ``GAIN_MARGIN_DB`` (Nyquist,
    delays exact) for the one-to-one pilot on the standard task at three sizes and two thresholds.
    Before the design checked it, the pilots at 0.05 RMS with 1°/s and 0.1 RMS with 3°/s fell short of
    that margin there."""
    disturbance = forcing.sum_of_sines(DISTURBANCE.multiples, seed=1, std=std, measurement_time_s=T_S)
    pilot = multimodal.multimodal_model(
        ELEMENT, multimodal.one_to_one, REMNANT, rate_threshold_radps=np.radians(threshold_deg_s),
        disturbance=disturbance,
    )  # fmt: skip
    assert pilot.motion_gain > 0 and pilot.threshold_gain < 1.0
    w = np.logspace(-3, 2.5, 3000)
    whole = dataclasses.replace(pilot, threshold_gain=1.0).open_loop(ELEMENT, multimodal.one_to_one, w)
    integrators, unstable = lti.pole_counts(np.linalg.eigvals(ELEMENT.dominant.A))
    assert not lti.closed_loop_unstable_poles(whole, integrators, unstable)
    crossings = lti.negative_real_axis_crossings(whole)
    assert np.all(np.abs(20 * np.log10(np.abs(whole[crossings]))) >= multimodal.GAIN_MARGIN_DB - 1e-6)


def test_a_redesigned_pilot_takes_over_the_state_as_if_it_had_flown_from_the_start() -> None:
    """``continued_state``: the pilot designed against a small disturbance (1°/s threshold, N 0.77, 0.20 s
    of visual lead) flies 10 s of errors and felt motion, then the one designed against three times it
    (N 0.92, no lead, other gains) takes its state over: from the switch on its control is, to 1e-12 of
    its RMS, what it gives having flown the same inputs from the start. From a pilot with no threshold
    the neuromuscular mode's memory of what passed the old one decays (ζ 0.25 at 12 rad/s: by e in
    0.33 s): measured 2 % of the RMS 1 s after the switch, 0.1 % 2 s after. A pilot with another visual
    delay cannot take the state over."""
    big = dataclasses.replace(DISTURBANCE, amplitudes=3 * DISTURBANCE.amplitudes)
    threshold = np.radians(1.0)
    small_task, big_task = (
        multimodal.multimodal_model(
            ELEMENT, multimodal.one_to_one, REMNANT, rate_threshold_radps=threshold, disturbance=d
        )
        for d in (DISTURBANCE, big)
    )
    assert small_task.visual_lead_s > 0.1 and big_task.visual_lead_s == 0.0
    assert big_task.threshold_gain - small_task.threshold_gain > 0.1
    rng = np.random.default_rng(3)
    n, switch = 2000, 1000
    errors, rates = rng.normal(0.0, 0.05, n), rng.normal(0.0, np.radians(3.0), n)

    def fly(first: multimodal.MultimodalPilot, then: multimodal.MultimodalPilot) -> np.ndarray:
        state, out = first.initial_state(DT, seed=7), []
        for i in range(n):
            if i == switch:
                state = then.continued_state(state, first)
            out.append((first if i < switch else then).step(state, errors[i], rates[i], DT))
        return np.array(out)

    alone = fly(big_task, big_task)
    rms = np.std(alone)
    np.testing.assert_allclose(fly(small_task, big_task)[switch:], alone[switch:], rtol=0, atol=1e-12 * rms)
    no_threshold = multimodal.multimodal_model(ELEMENT, multimodal.one_to_one, REMNANT)
    gap = np.abs(fly(no_threshold, big_task) - alone)
    assert gap[switch + 100 :].max() < 0.03 * rms
    assert gap[switch + 200 :].max() < 0.003 * rms
    slower = dataclasses.replace(
        big_task, visual=dataclasses.replace(big_task.visual, delay_s=big_task.visual.delay_s + 0.05)
    )
    with pytest.raises(ValueError, match="another visual delay_s"):
        slower.continued_state(big_task.initial_state(DT), big_task)
