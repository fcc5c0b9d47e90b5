"""Washout parameter sweeps and one-parameter optimisation against the perceived-error metric.

The cost of an algorithm on a set of motion histories is the mean over the histories of the perceived
RMS errors in threshold units: ‖perceived specific-force error‖ / 0.17 m/s² + ‖perceived angular-rate
error‖ / 3 deg/s (the x-axis and roll perception thresholds of REFERENCES), so that one just-noticeable
error of either kind counts the same. Runs go through the safety stage, so the cost is that of the
motion the platform really makes.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar

from cueing.experiment import run_cueing
from cueing.manoeuvres import MotionHistory
from cueing.metrics import score
from cueing.platform import PlatformGeometry
from cueing.washout.base import WashoutAlgorithm
from pilot_models.vestibular import ANGULAR_RATE_THRESHOLD_RADPS, SPECIFIC_FORCE_THRESHOLD_MPS2


@dataclass(frozen=True)
class SweepPoint:
    """One parameter value: its cost (threshold units) and the envelope violations of its runs (0)."""

    value: float
    cost: float
    envelope_violations: int


def perceived_cost(
    algorithm_for: Callable[[], WashoutAlgorithm],
    histories: Sequence[MotionHistory],
    geometry: PlatformGeometry,
) -> SweepPoint:
    """Cost of the algorithm made by ``algorithm_for`` (a fresh one per history) on ``histories``."""
    costs, violations = [], 0
    for history in histories:
        run = run_cueing(history, algorithm_for(), geometry)
        s = score(history, run, geometry)
        costs.append(
            s.perceived_specific_force_error_mps2 / SPECIFIC_FORCE_THRESHOLD_MPS2[0]
            + s.perceived_angular_rate_error_radps / ANGULAR_RATE_THRESHOLD_RADPS[0]
        )
        violations += run.envelope_violations
    return SweepPoint(float("nan"), float(np.mean(costs)), violations)


def sweep(
    algorithm_with: Callable[[float], WashoutAlgorithm],
    values: Sequence[float],
    histories: Sequence[MotionHistory],
    geometry: PlatformGeometry,
) -> list[SweepPoint]:
    """The cost at each parameter value; ``algorithm_with(value)`` builds the algorithm to try."""
    points = []
    for value in values:
        point = perceived_cost(lambda value=value: algorithm_with(value), histories, geometry)
        points.append(SweepPoint(float(value), point.cost, point.envelope_violations))
    return points


def optimise(
    algorithm_with: Callable[[float], WashoutAlgorithm],
    bounds: tuple[float, float],
    histories: Sequence[MotionHistory],
    geometry: PlatformGeometry,
    tolerance: float = 1e-2,
) -> SweepPoint:
    """The value in ``bounds`` minimising the cost (bounded Brent search, absolute ``tolerance``)."""
    result = minimize_scalar(
        lambda value: perceived_cost(lambda: algorithm_with(value), histories, geometry).cost,
        bounds=bounds,
        method="bounded",
        options={"xatol": tolerance},
    )
    best = perceived_cost(lambda: algorithm_with(float(result.x)), histories, geometry)
    return SweepPoint(float(result.x), best.cost, best.envelope_violations)
