"""The dominant realisation (pilot_models/lti.py ``dominant_realisation``, ``ControlledElement.dominant``)
and the pole counts a Nyquist test takes on it: the controlled elements' integrators, an unstable pole
counted where the output sees it and left out where it is coupled too weakly to matter, and airframes
whose minimal realisation has a spurious unstable Ritz value (the C172's pitch attitude, weakly coupled
to its lateral modes by its products of inertia) or keeps their weakly coupled unstable spiral."""

from __future__ import annotations

from functools import partial

import numpy as np
import pytest
from scipy import signal

from pilot_models import elements, lti, ocm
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
    assert lti.pole_counts(np.linalg.eigvals(element.dominant.A)) == counts
    np.testing.assert_allclose(
        lti.continuous_response(element.dominant, W),
        lti.continuous_response(element.continuous, W),
        rtol=1e-9,
    )


@pytest.mark.parametrize(("coupling", "unstable"), [(1e-6, 0), (1e-1, 1)])
def test_an_unstable_mode_counts_where_the_output_sees_it(coupling: float, unstable: int) -> None:
    """K/s beside an unstable mode at +0.01 1/s that reaches the output through ``coupling``: at 1e-6
    its term stays below 1e-3 of |H| on the grid and the loop leaves it out; at 0.1 it counts."""
    a = np.array([[0.0, 0.0], [0.0, 0.01]])
    system = signal.StateSpace(a, np.array([[1.0], [1.0]]), np.array([[1.5, coupling]]), np.zeros((1, 1)))
    assert lti.pole_counts(np.linalg.eigvals(lti.dominant_realisation(system, W).A)) == (1, unstable)


def _attitude_element(tas_mps: float, axis: str) -> elements.ControlledElement:
    c172 = load_aircraft("c172")
    trim = trim_straight_level(c172, 1000.0, tas_mps)
    to_controls = partial(controls_from_pilot, c172, trim.controls)
    angle = 1 if axis == "stick_pitch" else 0
    motion = synthetic_pilot.linearised_motion(c172, trim, to_controls, axis, angle, 0.002)
    return synthetic_pilot.attitude_element(motion, axis)


def test_the_c172s_pitch_attitude_is_its_own_modes() -> None:
    """At 50 m/s all its modes are stable, but its minimal realisation (1e-9) has a Ritz value at +0.0004
    1/s in the place of its height mode (−0.0008) and heading (0), reached through the density's
    gradient, the products of inertia, the propeller's torque and gyroscopic moment and the CG off the
    centre line (before them, +0.0002 1/s): counted on it, a multimodal pilot found no stable pitch loop.
    Its dominant realisation is every mode but the heading's, the system's own poles, within 3e-4 of its
    response on the grid (measured 4e-9)."""
    element = _attitude_element(50.0, "stick_pitch")
    poles = np.linalg.eigvals(element.continuous.A)
    assert np.all(poles.real < 1e-8)
    assert lti.pole_counts(np.linalg.eigvals(lti.minimal_realisation(element.continuous).A)) == (0, 1)
    kept = np.linalg.eigvals(element.dominant.A)
    assert len(kept) == 9 and lti.pole_counts(kept) == (0, 0)
    assert all(np.min(np.abs(poles - p)) < 1e-6 * max(abs(p), 1.0) for p in kept)
    np.testing.assert_allclose(
        lti.continuous_response(element.dominant, W),
        lti.continuous_response(element.continuous, W),
        rtol=3e-4,
    )


def test_the_c172s_unstable_spiral_is_in_its_attitudes_and_its_heading_is_not() -> None:
    """At 40 m/s its spiral is unstable (+0.0070 1/s): the roll attitude's dominant realisation has it,
    and so has the pitch attitude's (through the lift's roll moment about the CG off the centre line
    and the propeller's gyroscopic moment); the heading, the positions and the quaternion's norm, which no
    attitude sees, drop out: in the quaternion's four components the heading's pole was +2.5e-6 1/s,
    mixed with tilt, and with it the roll attitude's dominant realisation lost the spiral."""
    roll, pitch = (_attitude_element(40.0, axis) for axis in ("stick_roll", "stick_pitch"))
    poles = np.linalg.eigvals(roll.continuous.A)
    assert np.max(poles.real) == pytest.approx(0.0070, abs=5e-4)
    assert np.sum(np.abs(poles) < 1e-7) == 3  # heading, north, east: neutral
    for element in (roll, pitch):
        kept = np.linalg.eigvals(element.dominant.A)
        assert lti.pole_counts(kept) == (0, 1)
        assert np.all(np.abs(kept) > 1e-4)


@pytest.mark.parametrize(
    ("tas_mps", "axis"), [(50.0, "stick_pitch"), (50.0, "stick_roll"), (40.0, "stick_roll")]
)
def test_the_optimal_control_model_designs_on_the_c172s_attitudes(tas_mps: float, axis: str) -> None:
    """The OCM takes the dominant realisation as its internal model: on the C172's pitch attitude the
    minimal realisation's spurious unstable pole left its noise levels without a fixed point (the bench's
    pitch-hold), and the dominant realisation unbalanced (|C| 6964, |B| 2) the roll attitude's; with the
    unstable spiral at 40 m/s it still designs (the roll loop holds it). Sampled at 10 ms, as the sim's."""
    element = _attitude_element(tas_mps, axis)
    sampled = elements.from_lti(element.continuous, 0.01, element.name)
    pilot = ocm.optimal_control_model(sampled)
    assert all(0.0 < s < 10.0 for s in pilot.closed_loop_std)
