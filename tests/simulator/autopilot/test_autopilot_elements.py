"""Control elements against the exact responses of their continuous prototypes and their limits."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal

from simulator.autopilot.elements import (
    PID,
    Biquad,
    FirstOrderLowPass,
    GainSchedule,
    LeadLag,
    PositionLimiter,
    RateLimiter,
    SecondOrderLowPass,
    Washout,
)

DT = 0.01


def _run(element, inputs) -> np.ndarray:
    return np.array([element.update(float(u)) for u in inputs])


def _tustin(num, den, inputs, dt=DT) -> np.ndarray:
    """scipy's own bilinear discretisation of the prototype, run on ``inputs``."""
    numd, dend, _ = signal.cont2discrete((num, den), dt, method="bilinear")
    return signal.lfilter(np.squeeze(numd), dend, inputs)


@pytest.mark.parametrize(
    ("element", "num", "den"),
    [
        (LeadLag(2.0, 0.5, 0.1, DT), [1.0, 2.0], [0.1, 1.0]),
        (Washout(1.5, DT), [1.5, 0.0], [1.5, 1.0]),
    ],
)
def test_tustin_elements_match_scipy_bilinear(element, num, den) -> None:
    rng = np.random.default_rng(1)
    u = rng.standard_normal(500)
    assert np.allclose(_run(element, u), _tustin(num, den, u), atol=1e-12)


def test_step_responses_converge_to_continuous_ones() -> None:
    """Tustin integrates a sampled step as a ramp over the first sample, i.e. a step half a sample
    late: output k (after k + 1 samples) matches the exact continuous response at (k + 1/2) dt to O(dt²)
    (here < 0.3 %)."""
    t = np.arange(1200) * 0.5 * DT  # exact response on a half-sample grid
    for element, num, den in (
        (LeadLag(2.0, 0.5, 0.1, DT), [1.0, 2.0], [0.1, 1.0]),
        (Washout(1.5, DT), [1.5, 0.0], [1.5, 1.0]),
        (SecondOrderLowPass(4.0, 0.3, DT), [16.0], [1.0, 2.4, 16.0]),
    ):
        y = _run(element, np.ones(600))
        exact = signal.step((num, den), T=t)[1][1::2]  # at (k + 1/2) dt
        assert np.max(np.abs(y - exact)) < 3e-3 * max(1.0, np.max(np.abs(exact)))


def test_second_order_low_pass_prewarped_at_its_natural_frequency() -> None:
    f = SecondOrderLowPass(20.0, 0.2, DT)
    _, h = signal.freqz([f.b0, f.b1, f.b2], [1.0, f.a1, f.a2], worN=[20.0 * DT])
    exact = 1.0 / (2j * 0.2)  # the prototype at s = j wn
    assert abs(h[0] - exact) < 1e-9 * abs(exact)


def test_first_order_low_pass_is_exact_at_the_samples() -> None:
    f = FirstOrderLowPass(0.7, DT)
    y = _run(f, np.ones(300))
    t = np.arange(1, 301) * DT
    assert np.allclose(y, 1.0 - np.exp(-t / 0.7), atol=1e-12)


def test_reset_starts_in_steady_state() -> None:
    for element in (LeadLag(2.0, 0.5, 0.1, DT), SecondOrderLowPass(4.0, 0.3, DT), FirstOrderLowPass(1.0, DT)):
        element.reset(3.0)
        dc = 2.0 if isinstance(element, LeadLag) else 1.0
        assert np.allclose(_run(element, np.full(50, 3.0 / dc)), 3.0, atol=1e-12)
    w = Washout(2.0, DT)
    w.reset(0.0, 5.0)
    assert np.allclose(_run(w, np.full(50, 5.0)), 0.0, atol=1e-12)


def test_rate_and_position_limiters() -> None:
    r = RateLimiter(2.0, DT)
    y = _run(r, np.ones(100))
    assert np.allclose(np.diff(np.concatenate([[0.0], y]))[:50], 0.02)
    assert y[-1] == 1.0
    r.reset(-1.0)
    assert r.update(-1.0) == -1.0
    p = PositionLimiter(-0.5, 0.25)
    assert p.update(1.0) == 0.25 and p.limited
    assert p.update(-0.1) == -0.1 and not p.limited
    with pytest.raises(ValueError, match="low < high"):
        PositionLimiter(1.0, 1.0)


def test_pid_without_limits_is_the_continuous_pi_with_filtered_derivative() -> None:
    kp, ki, kd, tau = 1.5, 0.8, 0.3, 0.05
    pid = PID(kp, ki, kd, DT, tau_d_s=tau)
    rng = np.random.default_rng(2)
    e = rng.standard_normal(400)
    # kp + ki/s + kd s/(tau s + 1) over a common denominator s (tau s + 1)
    num = [kp * tau + kd, kp + ki * tau, ki]
    den = [tau, 1.0, 0.0]
    assert np.allclose(_run(pid, e), _tustin(num, den, e), atol=1e-10)


@pytest.mark.parametrize("scheme", ["clamp", "back_calculation"])
def test_pid_anti_windup_recovers_quickly(scheme: str) -> None:
    """A long saturation must not wind the integral up: when the error reverses, the output leaves the
    limit within a short time (an unprotected integrator would stay saturated for ~the saturation time)."""
    pid = PID(0.5, 2.0, 0.0, DT, out_min=-1.0, out_max=1.0, anti_windup=scheme)
    y = _run(pid, np.full(1000, 2.0))  # 10 s of saturation
    assert y.max() == 1.0
    assert pid.integral < 1.5
    y = _run(pid, np.full(300, -0.5))
    assert np.any(y[:60] < 1.0)  # off the limit within 0.6 s
    naive = PID(0.5, 2.0, 0.0, DT, out_min=-1.0, out_max=1.0, anti_windup="back_calculation", kt=0.0)
    _run(naive, np.full(1000, 2.0))
    assert naive.integral > 30.0  # kt = 0: no protection, the integral winds up to 40
    assert np.all(_run(naive, np.full(300, -0.5)) == 1.0)  # and holds the output at the limit


def test_pid_reset_is_bumpless_and_gain_changes_do_not_bump() -> None:
    pid = PID(2.0, 1.0, 0.0, DT)
    pid.reset(0.3, error=0.1)
    assert abs(pid.update(0.1) - (0.3 + 1.0 * DT * 0.1)) < 1e-12
    before = pid.update(0.0)
    pid.set_gains(5.0, 3.0, 0.0)
    assert abs(pid.update(0.0) - before) < 1e-12


def test_gain_schedule_interpolates_and_holds_the_ends() -> None:
    g = GainSchedule("qbar_pa", [1000.0, 2000.0, 4000.0], {"k": [1.0, 3.0, 4.0], "m": [0.0, 0.0, 1.0]})
    assert g(1500.0) == {"k": 2.0, "m": 0.0}
    assert g(3000.0)["k"] == 3.5
    assert g(0.0)["k"] == 1.0 and g(1e6)["k"] == 4.0
    with pytest.raises(ValueError, match="increase strictly"):
        GainSchedule("mach", [0.5, 0.5], {"k": [1.0, 2.0]})
    with pytest.raises(ValueError, match="3 breakpoints"):
        GainSchedule("mach", [0.3, 0.5, 0.7], {"k": [1.0, 2.0]})
    with pytest.raises(ValueError, match="qbar_pa"):
        GainSchedule("tas", [1.0], {"k": [1.0]})


def test_bad_parameters_are_named() -> None:
    with pytest.raises(ValueError, match="tau_s"):
        Washout(0.0, DT)
    with pytest.raises(ValueError, match="dt_s"):
        FirstOrderLowPass(1.0, math.nan)
    with pytest.raises(ValueError, match="improper"):
        Biquad([1.0, 0.0, 0.0], [1.0, 1.0], DT)
    with pytest.raises(ValueError, match="anti_windup"):
        PID(1.0, 0.0, 0.0, DT, anti_windup="none")
