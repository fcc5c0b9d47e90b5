"""The generated RK4 step against the textbook loop, element for element; the airframe against its
recorded trajectory."""

from __future__ import annotations

import json
import math
import random

import pytest

from simulator.rigid_body import rk4_step
from tests.simulator.airframe_trajectory import AIRCRAFT, EVERY, PATH, STEPS, fly


def loop_rk4(f, x, dt):
    """Classical RK4 written as loops, quaternion (6-9) renormalised: the reference."""
    k1 = f(x)
    k2 = f(tuple(a + 0.5 * dt * b for a, b in zip(x, k1, strict=True)))
    k3 = f(tuple(a + 0.5 * dt * b for a, b in zip(x, k2, strict=True)))
    k4 = f(tuple(a + dt * b for a, b in zip(x, k3, strict=True)))
    y = [
        a + dt / 6.0 * (b1 + 2.0 * (b2 + b3) + b4)
        for a, b1, b2, b3, b4 in zip(x, k1, k2, k3, k4, strict=True)
    ]
    n = math.sqrt(sum(v * v for v in y[6:10]))
    y[6:10] = [v * (1.0 / n) for v in y[6:10]]
    return tuple(y)


@pytest.mark.parametrize("n", [13, 17, 21])
def test_rk4_step_is_the_loop_rk4_exactly(n: int) -> None:
    rng = random.Random(n)
    gains = [rng.uniform(-2.0, 2.0) for _ in range(n)]

    def f(s):  # nonlinear, couples every state, so each stage's input matters
        total = sum(s)
        return tuple(g * math.sin(v) + 0.1 * total for g, v in zip(gains, s, strict=True))

    x = tuple(rng.uniform(-1.0, 1.0) for _ in range(n))
    for dt in (0.002, 0.05, 0.3):
        assert rk4_step(f, x, dt) == loop_rk4(f, x, dt)
    y = rk4_step(f, x, 0.05)
    assert math.isclose(sum(v * v for v in y[6:10]), 1.0, rel_tol=1e-15)


def test_rk4_step_needs_the_quaternion_and_rates_of_the_state_length() -> None:
    with pytest.raises(ValueError, match="quaternion at indices 6-9, got 9 elements"):
        rk4_step(lambda s: s, (1.0,) * 9, 0.1)
    with pytest.raises(ValueError):
        rk4_step(lambda s: s[:12], (1.0,) * 13, 0.1)


@pytest.mark.parametrize("name", AIRCRAFT)
def test_the_airframe_flies_the_recorded_trajectory(name: str) -> None:
    """The speed work keeps the airframe's step: within 1e-12 relative of the trajectory recorded
    before it (3 s of doublets in a gusty wind, see tests/simulator/airframe_trajectory.py)."""
    record = json.loads(PATH.read_text())[name]
    samples = fly(name, record["start"], record["controls"])
    assert len(samples) == len(record["samples"]) == STEPS // EVERY
    for k, (mine, recorded) in enumerate(zip(samples, record["samples"], strict=True)):
        for i, (a, b) in enumerate(zip(mine, recorded, strict=True)):
            assert math.isclose(a, b, rel_tol=1e-12, abs_tol=1e-15), (name, k, i, a, b)
    assert max(abs(a - b) for a, b in zip(samples[-1][3:6], record["start"][3:6], strict=True)) > 0.1
