"""The actuators' generated rates (Actuator.rates, compiled from Actuator.rates_source) against the
dynamics of simulator/actuators.py's docstring written out as plain Python, element for element."""

from __future__ import annotations

import math
import random

import pytest

from simulator.actuators import Actuator


def reference_rates(a: Actuator, state: tuple[float, ...], command_rad: float) -> tuple[float, ...]:
    """The module docstring's dynamics: the command clamped to ±max_rad; order 1 δ̇ = clamp((δc − δ)/τ,
    ±rate_max); order 2 δ̈ = ωn² (δc − δ) − 2 ζ ωn δ̇, cut at the rate and position limits."""
    if a.order == 0:
        return ()
    command = min(max(command_rad, -a.max_rad), a.max_rad) if command_rad == command_rad else command_rad
    if a.order == 1:
        rate = (command - state[0]) / a.time_constant_s
        return (min(max(rate, -a.rate_max_radps), a.rate_max_radps) if rate == rate else rate,)
    position, rate = state
    wn = a.natural_frequency_radps
    accel = wn * wn * (command - position) - 2.0 * a.damping_nd * wn * rate
    if (rate >= a.rate_max_radps and accel > 0.0) or (rate <= -a.rate_max_radps and accel < 0.0):
        accel = 0.0
    if (position >= a.max_rad and rate > 0.0) or (position <= -a.max_rad and rate < 0.0):
        return (0.0, min(accel, 0.0) if rate > 0.0 else max(accel, 0.0))
    return (rate, accel)


@pytest.mark.parametrize("order", [0, 1, 2])
def test_generated_rates_are_the_reference_dynamics(order: int) -> None:
    rng = random.Random(order)
    for _ in range(3000):
        max_rad = rng.uniform(0.1, 1.0)
        actuator = Actuator(
            max_rad=max_rad,
            rate_max_radps=rng.choice((math.inf, rng.uniform(0.1, 3.0))),
            order=order,
            time_constant_s=rng.uniform(0.01, 1.0) if order == 1 else 0.0,
            natural_frequency_radps=rng.uniform(1.0, 50.0) if order == 2 else 0.0,
            damping_nd=rng.uniform(0.1, 1.0) if order == 2 else 0.0,
        )
        state = tuple(rng.choice((rng.uniform(-1.2, 1.2), max_rad, -max_rad, 0.0)) for _ in range(order))
        command = rng.choice((rng.uniform(-2.0, 2.0), max_rad, -max_rad, math.nan))
        got, expected = actuator.rates(state, command), reference_rates(actuator, state, command)
        assert repr(got) == repr(expected), (actuator, state, command)  # repr: NaN equal to NaN


def test_rates_source_names_its_rates_after_the_actuator() -> None:
    lines, namespace, rates = Actuator(0.4, 1.0, 1, 0.05).rates_source("elevator", ("el",), "de")
    assert rates == ("elevator_rate",)
    assert namespace["elevator_tau"] == 0.05 and namespace["elevator_max"] == 0.4
    assert any("de" in line and "el" in line for line in lines)
