"""Actuator dynamics (simulator.actuators): limits and zeroth-, first- and second-order responses."""

from __future__ import annotations

import math

import pytest

from simulator.actuators import Actuator


def integrate(actuator: Actuator, command: float, seconds: float, dt: float = 1e-4) -> tuple[float, ...]:
    state = actuator.equilibrium(0.0)
    for _ in range(round(seconds / dt)):  # explicit Euler: fine at dt = 0.1 ms for these tests
        state = tuple(s + dt * r for s, r in zip(state, actuator.rates(state, command), strict=True))
    return state


def test_order_zero_follows_the_clamped_command() -> None:
    a = Actuator(max_rad=0.3)
    assert a.equilibrium(1.0) == () and a.position((), 1.0) == 0.3 and a.position((), -0.1) == -0.1


def test_first_order_time_constant() -> None:
    a = Actuator(max_rad=0.5, order=1, time_constant_s=0.05)
    (position,) = integrate(a, 0.01, 0.05)
    assert position == pytest.approx(0.01 * (1 - math.exp(-1)), rel=2e-3)  # 63 % after one τ


def test_second_order_overshoot_and_limits() -> None:
    a = Actuator(max_rad=0.5, rate_max_radps=10.0, order=2, natural_frequency_radps=50.0, damping_nd=0.5)
    peak = max(integrate(a, 0.01, t)[0] for t in (0.05, 0.07, 0.08, 0.1))
    assert peak == pytest.approx(0.01 * (1 + math.exp(-math.pi * 0.5 / math.sqrt(0.75))), rel=0.02)
    slow = Actuator(max_rad=0.5, rate_max_radps=1.0, order=2, natural_frequency_radps=50.0, damping_nd=0.7)
    position, rate = integrate(slow, 0.4, 0.2)
    # rate limited at 1 rad/s; a hard limit overshoots by at most one step of δ̈ (ωn² 0.4 dt = 0.1 rad/s)
    assert abs(rate) <= 1.1 and position < 0.22
    assert integrate(slow, 5.0, 2.0)[0] <= 0.5 + 1e-9  # position limit


def test_bad_actuators_are_refused() -> None:
    with pytest.raises(ValueError, match="order"):
        Actuator(max_rad=0.3, order=3)
    with pytest.raises(ValueError, match="time_constant_s"):
        Actuator(max_rad=0.3, order=1)
