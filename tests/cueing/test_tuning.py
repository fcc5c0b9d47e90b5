"""Parameter sweep and optimisation of a washout parameter against the perceived-error cost."""

from __future__ import annotations

import numpy as np

from cueing.manoeuvres import pitch_doublet
from cueing.platform import moog_6dof2000e
from cueing.tuning import optimise, sweep
from cueing.washout import ClassicalParameters, ClassicalWashout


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
