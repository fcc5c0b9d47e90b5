"""Parameter sweep and optimisation of a washout parameter against the perceived-error cost."""

from __future__ import annotations

import numpy as np
import pytest

from cueing.manoeuvres import pitch_doublet, standard_manoeuvres
from cueing.platform import moog_6dof2000e
from cueing.tuning import KNOBS, history_costs, optimise, sweep, tune
from cueing.washout import ClassicalParameters, ClassicalWashout, NeutralWashout

UNTUNED_CLASSICAL = ClassicalParameters(
    specific_force_scale=np.array([0.5, 0.5, 0.5]),
    translational_omega_radps=np.array([2.0, 2.0, 2.5]),
    tilt_omega_radps=5.0,
    tilt_rate_limit_radps=float(np.radians(3.0)),
    angular_rate_scale=np.array([0.5, 0.5, 0.5]),
    rotational_omega_radps=np.array([1.0, 1.0, 1.0]),
)
"""The classical defaults before tuning (inside the REFERENCES ranges, not tuned)."""


def classical_with_rate_scale(scale: float) -> ClassicalWashout:
    return ClassicalWashout(ClassicalParameters(angular_rate_scale=np.full(3, scale)))


def test_sweep_and_optimise_the_rotational_scale_on_a_pitch_doublet() -> None:
    """No rotation (scale 0) is worse than some; the optimum beats every swept value; no violations."""
    geometry = moog_6dof2000e()
    histories = [pitch_doublet(dt_s=0.02)]
    points = sweep(classical_with_rate_scale, [0.0, 0.5, 1.0], histories, geometry)
    assert all(p.envelope_violations == 0 for p in points)
    assert min(p.cost for p in points[1:]) < points[0].cost
    best = optimise(classical_with_rate_scale, (0.0, 1.0), histories, geometry, tolerance=0.05)
    assert best.cost <= min(p.cost for p in points) + 1e-9
    assert best.envelope_violations == 0


def test_tune_searches_several_parameters_and_never_returns_worse_than_its_start() -> None:
    """A small budget on a short doublet: within budget, no worse than the defaults, no violations."""
    geometry = moog_6dof2000e()
    histories = [pitch_doublet(dt_s=1 / 30)]
    result = tune("classical", histories, geometry, budget=6)
    assert result.evaluations <= 6
    assert result.best_cost <= result.start_cost
    assert result.start_violations == result.best_violations == 0
    assert set(result.values(result.best)) == {knob.name for knob in KNOBS["classical"]}
    for knob in KNOBS["classical"]:  # the search stays inside each knob's range
        assert knob.low * (1 - 1e-12) <= knob.get(result.best) <= knob.high * (1 + 1e-12)
    with pytest.raises(ValueError, match="cannot tune 'mpc'"):
        tune("mpc", histories, geometry)
    with pytest.raises(ValueError, match="budget"):
        tune("classical", histories, geometry, budget=0)


def test_the_shipped_defaults_beat_the_untuned_ones_and_no_motion_on_the_standard_set() -> None:
    """The classical defaults found by ``flightloop cueing tune`` (60 Hz, the whole standard set) cost
    10 % less than the untuned values they replaced, and beat no motion on every manoeuvre (the untuned
    ones did not on the coordinated turn)."""
    geometry = moog_6dof2000e()
    histories = standard_manoeuvres(1 / 60)
    old, _ = history_costs(lambda: ClassicalWashout(UNTUNED_CLASSICAL), histories, geometry)
    new, violations = history_costs(ClassicalWashout, histories, geometry)
    still, _ = history_costs(NeutralWashout, histories, geometry)
    assert violations == 0
    assert np.mean(new) < 0.9 * np.mean(old), (new, old)
    assert all(n < s for n, s in zip(new, still, strict=True)), (new, still)
    assert old[2] > still[2]  # the untuned classical was worse than no motion on the coordinated turn
