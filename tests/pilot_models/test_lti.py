"""The pole counts a Nyquist test takes (pilot_models/lti.py ``loop_pole_counts``): the controlled
elements' integrators, an unstable pole counted where the output sees it and left out where it is
coupled too weakly to matter, and an airframe whose minimal realisation has a spurious unstable Ritz
value (the C172's pitch attitude, weakly coupled to its lateral modes by its products of inertia)."""

from __future__ import annotations

from functools import partial

import numpy as np
import pytest
from scipy import signal

from pilot_models import elements, lti
from simulator import synthetic_pilot
from simulator.aircraft import load_aircraft
from simulator.sim_node import controls_from_pilot
from simulator.trim import trim_straight_level

W = np.logspace(-3, 2.5, 3000)


@pytest.mark.parametrize(
    ("element", "counts"),
    [
        (elements.gain(2.0, 0.01), (0, 0)),
        (elements.integrator(1.5, 0.01), (1, 0)),
        (elements.double_integrator(3.0, 0.01), (2, 0)),
        (elements.from_lti(([1.0], [1.0, -0.5]), 0.01), (0, 1)),
        (elements.from_lti(([1.0, 1.0], [1.0, -0.5, 2.0]), 0.01), (0, 2)),
    ],
    ids=lambda v: getattr(v, "name", str(v)),
)
def test_the_counts_of_plain_elements(element, counts: tuple[int, int]) -> None:
    assert lti.loop_pole_counts(element.continuous, W) == counts


@pytest.mark.parametrize(("coupling", "unstable"), [(1e-6, 0), (1e-1, 1)])
def test_an_unstable_mode_counts_where_the_output_sees_it(coupling: float, unstable: int) -> None:
    """K/s beside an unstable mode at +0.01 1/s that reaches the output through ``coupling``: at 1e-6
    its term stays below 1e-3 of |H| on the grid and the loop leaves it out; at 0.1 it counts."""
    a = np.array([[0.0, 0.0], [0.0, 0.01]])
    system = signal.StateSpace(a, np.array([[1.0], [1.0]]), np.array([[1.5, coupling]]), np.zeros((1, 1)))
    assert lti.loop_pole_counts(system, W) == (1, unstable)


def test_the_c172s_pitch_attitude_has_no_unstable_pole() -> None:
    """At 50 m/s all its modes are stable, but its minimal realisation (1e-9) has a Ritz value at +0.0002
    1/s in the place of its height mode (−0.0007) and spiral (−0.019), reached through the density's
    gradient and the products of inertia: counted from the minimal realisation, a multimodal pilot found
    no stable pitch loop on it at all."""
    c172 = load_aircraft("c172")
    trim = trim_straight_level(c172, 1000.0, 50.0)
    to_controls = partial(controls_from_pilot, c172, trim.controls)
    motion = synthetic_pilot.linearised_motion(c172, trim, to_controls, "stick_pitch", 1, 0.002)
    element = synthetic_pilot.attitude_element(motion, "stick_pitch")
    assert np.all(np.linalg.eigvals(element.continuous.A).real < 1e-9)
    assert lti.pole_counts(np.linalg.eigvals(lti.minimal_realisation(element.continuous).A)) == (0, 1)
    assert lti.loop_pole_counts(element.continuous, W) == (0, 0)
