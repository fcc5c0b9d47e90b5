"""Vestibular models: transfer functions, discrete filters, time constants (REFERENCES, after Zacharias)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal

from pilot_models.vestibular import (
    CANAL_PITCH,
    CANAL_ROLL,
    CANAL_YAW,
    OTOLITH,
    DiscreteFilter,
    canal_transfer_function,
    frequency_response,
    otolith_transfer_function,
    perceived_angular_rate,
    perceived_specific_force,
    perception_gain,
)

DT_S = 0.005


def canal_by_hand(omega: np.ndarray, tau_l: float, tau_s: float, tau_a: float) -> np.ndarray:
    s = 1j * omega
    return tau_a * tau_l * s**2 / ((1 + tau_a * s) * (1 + tau_l * s) * (1 + tau_s * s))


def test_canal_and_otolith_frequency_responses_match_the_published_transfer_functions() -> None:
    """Polynomial forms equal the factored REFERENCES forms (to rounding, 1e-12)."""
    omega = np.logspace(-3, 2, 60)
    for params, (tl, ts, ta) in (
        (CANAL_ROLL, (6.1, 0.1, 30)),
        (CANAL_PITCH, (5.3, 0.1, 30)),
        (CANAL_YAW, (10.2, 0.1, 30)),
    ):
        got = frequency_response(*canal_transfer_function(params), omega)
        assert got == pytest.approx(canal_by_hand(omega, tl, ts, ta), rel=1e-12)
    s = 1j * omega
    expected = 0.4 * (1 + 13.2 * s) / ((1 + 5.33 * s) * (1 + 0.66 * s))
    assert frequency_response(*otolith_transfer_function(), omega) == pytest.approx(expected, rel=1e-12)
    # canals: a band-pass with unit mid-band gain; otoliths: K at DC
    assert perception_gain(*canal_transfer_function(CANAL_ROLL)) == pytest.approx(1.0, abs=0.03)
    assert abs(frequency_response(*otolith_transfer_function(), [1e-6])[0]) == pytest.approx(OTOLITH.gain)


def test_discrete_filters_reproduce_the_frequency_response() -> None:
    """A sinusoid through the Tustin filter settles to |H(jω)|, ∠H(jω) (warping at ω·dt ≤ 0.05: < 0.1 %)."""
    for num, den, omega in (
        (*canal_transfer_function(CANAL_PITCH), 2.0),
        (*otolith_transfer_function(), 0.5),
    ):
        t = np.arange(0, 200.0, DT_S)
        y = DiscreteFilter.from_transfer_function(num, den, DT_S).run(np.sin(omega * t))
        tail = t > 150.0
        H = frequency_response(num, den, [omega])[0]
        fitted = np.linalg.lstsq(
            np.column_stack([np.sin(omega * t[tail]), np.cos(omega * t[tail])]), y[tail], rcond=None
        )[0]
        assert complex(fitted[0], fitted[1]) == pytest.approx(H, rel=1e-3)


def test_step_responses_have_the_documented_time_constants() -> None:
    """Discrete step responses equal the analytic ones (scipy.signal.step on the same TF) to 1e-3 of the
    peak, and the filters' poles are exactly −1/τ. Tustin leads by half a sample, so the analytic
    response is taken at t + dt/2."""
    t = np.arange(0, 60.0, DT_S)
    half_steps = np.arange(0, 60.0, DT_S / 2)
    for num, den, taus in (
        (*canal_transfer_function(CANAL_YAW), (10.2, 0.1, 30.0)),
        (*otolith_transfer_function(), (5.33, 0.66)),
    ):
        assert np.sort(np.roots(den).real) == pytest.approx(np.sort(-1.0 / np.array(taus)), rel=1e-9)
        _, analytic = signal.step((num, den), T=half_steps)
        analytic = analytic[1::2]
        discrete = DiscreteFilter.from_transfer_function(num, den, DT_S).run(np.ones_like(t))
        assert np.max(np.abs(discrete - analytic)) < 1e-3 * np.max(np.abs(analytic))
    # After the short time constant has died out (t > 5 τS), the step responses are closed forms in the
    # long time constants; tolerance 2 % of the peak covers the e^(−5) remainder of the τS term (and,
    # for the canal, τS = 0.1 s neglected in the slow residues, ~1 %).
    _, yaw = signal.step(canal_transfer_function(CANAL_YAW), T=t)
    a, b = 1.0 / 30.0, 1.0 / 10.2
    closed = (b * np.exp(-b * t) - a * np.exp(-a * t)) / (b - a)  # velocity step: decay τL, undershoot τa
    late = t > 5 * 0.1
    assert np.max(np.abs(yaw[late] - closed[late])) < 0.02
    assert yaw[-1] < 0.0, "adaptation (τa) makes the canal undershoot after a sustained rotation"
    _, oto = signal.step(otolith_transfer_function(), T=t)
    k, ta, tl, ts = OTOLITH.gain, OTOLITH.tau_lead_s, OTOLITH.tau_long_s, OTOLITH.tau_short_s
    closed = k * (1.0 + (ta - tl) / (tl - ts) * np.exp(-t / tl))  # residue at −1/τL, to K·f at the end
    late = t > 5 * OTOLITH.tau_short_s
    assert np.max(np.abs(oto[late] - closed[late])) < 0.02 * np.max(oto)
    assert oto[-1] == pytest.approx(OTOLITH.gain, rel=1e-4)


def test_perceived_histories_start_at_rest() -> None:
    """A still pilot perceives gravity at the otolith gain and no rotation, from the first sample."""
    f = np.tile([0.0, 0.0, -9.80665], (400, 1))
    assert perceived_specific_force(f, DT_S) == pytest.approx(OTOLITH.gain * f)
    assert np.all(perceived_angular_rate(np.zeros((400, 3)), DT_S) == 0.0)
    with pytest.raises(ValueError, match="dt_s"):
        perceived_angular_rate(np.zeros((4, 3)), -1.0)
