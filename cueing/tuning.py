"""Washout parameter sweeps and optimisation against the perceived-error metric.

The cost of an algorithm on a set of motion histories is the mean over the histories of the perceived
RMS errors in threshold units: ‖perceived specific-force error‖ / 0.17 m/s² + ‖perceived angular-rate
error‖ / 3 deg/s (the x-axis and roll perception thresholds of REFERENCES), so that one just-noticeable
error of either kind counts the same. Runs go through the safety stage, so the cost is that of the
motion the platform really makes; a parameter set whose runs leave the envelope (none can, after the
safety stage) or whose design fails costs infinity.

:func:`sweep` and :func:`optimise` vary one parameter; :func:`tune` searches several at once
(:data:`KNOBS`: the parameters of each algorithm worth tuning, with their search ranges) by bounded
Nelder–Mead on log-scaled coordinates, from the algorithm's present parameters, within a budget of
cost evaluations.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.optimize import minimize, minimize_scalar

from cueing.experiment import run_cueing
from cueing.manoeuvres import MotionHistory
from cueing.metrics import CueingScores, score
from cueing.platform import PlatformGeometry
from cueing.safety import SafetyStage
from cueing.washout import ClassicalParameters, ClassicalWashout, OptimalParameters, OptimalWashout
from cueing.washout.base import WashoutAlgorithm
from pilot_models.vestibular import ANGULAR_RATE_THRESHOLD_RADPS, SPECIFIC_FORCE_THRESHOLD_MPS2


@dataclass(frozen=True)
class SweepPoint:
    """One parameter value: its cost (threshold units) and the envelope violations of its runs (0)."""

    value: float
    cost: float
    envelope_violations: int


def threshold_cost(scores: CueingScores) -> float:
    """One run's cost: perceived specific-force and angular-rate RMS errors in threshold units."""
    return (
        scores.perceived_specific_force_error_mps2 / SPECIFIC_FORCE_THRESHOLD_MPS2[0]
        + scores.perceived_angular_rate_error_radps / ANGULAR_RATE_THRESHOLD_RADPS[0]
    )


def history_costs(
    algorithm_for: Callable[[], WashoutAlgorithm],
    histories: Sequence[MotionHistory],
    geometry: PlatformGeometry,
) -> tuple[list[float], int]:
    """The cost on each history of the algorithm made by ``algorithm_for`` (a fresh one per history),
    and the envelope violations of all the runs."""
    costs, violations = [], 0
    for history in histories:
        run = run_cueing(history, algorithm_for(), geometry)
        costs.append(threshold_cost(score(history, run, geometry)))
        violations += run.envelope_violations
    return costs, violations


def perceived_cost(
    algorithm_for: Callable[[], WashoutAlgorithm],
    histories: Sequence[MotionHistory],
    geometry: PlatformGeometry,
) -> SweepPoint:
    """Mean cost of the algorithm made by ``algorithm_for`` (a fresh one per history) on ``histories``."""
    costs, violations = history_costs(algorithm_for, histories, geometry)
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


@dataclass(frozen=True)
class Knob:
    """One tuned parameter: ``field`` of the parameter dataclass (``indices`` of a 3-vector set together,
    None for a number), searched over [low, high] on a log scale (SI units of the field)."""

    name: str
    field: str
    indices: tuple[int, ...] | None
    low: float
    high: float

    def get(self, params: Any) -> float:
        """The knob's present value in ``params`` (the first of its indices)."""
        value = getattr(params, self.field)
        return float(value if self.indices is None else value[self.indices[0]])

    def set(self, params: Any, value: float) -> Any:
        """A copy of ``params`` with the knob at ``value``."""
        if self.indices is None:
            return dataclasses.replace(params, **{self.field: float(value)})
        array = np.array(getattr(params, self.field), dtype=float)
        array[list(self.indices)] = value
        return dataclasses.replace(params, **{self.field: array})


DEG = float(np.radians(1.0))
KNOBS: dict[str, tuple[Knob, ...]] = {
    "classical": (
        Knob("f_scale_xy", "specific_force_scale", (0, 1), 0.1, 1.0),
        Knob("f_scale_z", "specific_force_scale", (2,), 0.02, 1.0),
        Knob("hp_omega_xy_radps", "translational_omega_radps", (0, 1), 0.3, 10.0),
        Knob("hp_omega_z_radps", "translational_omega_radps", (2,), 0.1, 10.0),
        Knob("w_scale_roll", "angular_rate_scale", (0,), 0.02, 1.0),
        Knob("w_scale_pitch", "angular_rate_scale", (1,), 0.02, 1.0),
        Knob("w_scale_yaw", "angular_rate_scale", (2,), 0.02, 1.0),
        Knob("hp_omega_roll_pitch_radps", "rotational_omega_radps", (0, 1), 0.03, 3.0),
        Knob("hp_omega_yaw_radps", "rotational_omega_radps", (2,), 0.03, 3.0),
        Knob("tilt_omega_radps", "tilt_omega_radps", None, 0.5, 10.0),
        Knob("tilt_rate_limit_radps", "tilt_rate_limit_radps", None, 1.0 * DEG, 3.0 * DEG),
    ),
    "optimal": (
        Knob("perceived_force_weight", "perceived_force_weight", None, 0.05, 20.0),
        Knob("perceived_rate_weight", "perceived_rate_weight", None, 0.5, 200.0),
        Knob("position_weight", "position_weight", None, 0.3, 100.0),
        Knob("velocity_weight", "velocity_weight", None, 0.1, 40.0),
        Knob("angle_weight", "angle_weight", None, 0.05, 20.0),
        Knob("acceleration_weight", "acceleration_weight", None, 0.005, 1.0),
        Knob("rate_weight", "rate_weight", None, 0.05, 10.0),
        Knob("input_bandwidth_radps", "input_bandwidth_radps", None, 0.1, 10.0),
    ),
}
"""The tunable parameters per algorithm and their search ranges (classical: about the REFERENCES'
typical values, Reid & Nahon's high-pass ωn ≈ 1–2.5 rad/s and tilt rate ≈ 3 deg/s, but wider, so that
the search shows where the perceived-error optimum lies; the tilt rate at most the ≈ 3 deg/s perception
threshold: above it the cost's mean prefers faster tilt, worse than no motion in turbulence)."""
ALGORITHMS: dict[str, tuple[type, Callable[[Any], WashoutAlgorithm]]] = {
    "classical": (ClassicalParameters, ClassicalWashout),
    "optimal": (OptimalParameters, OptimalWashout),
}
"""Parameter class and constructor of each tunable algorithm."""


@dataclass(frozen=True)
class TuningResult:
    """A tuning run: the start and best parameters with their costs per history and overall."""

    algorithm: str
    knobs: tuple[Knob, ...]
    start: Any
    best: Any
    start_costs: list[float]
    best_costs: list[float]
    start_violations: int
    best_violations: int
    evaluations: int

    @property
    def start_cost(self) -> float:
        """Mean cost of the start parameters (threshold units)."""
        return float(np.mean(self.start_costs))

    @property
    def best_cost(self) -> float:
        """Mean cost of the best parameters found (threshold units)."""
        return float(np.mean(self.best_costs))

    def values(self, params: Any) -> dict[str, float]:
        """The knobs' values in ``params`` (the start or the best), SI."""
        return {knob.name: knob.get(params) for knob in self.knobs}

    def fields(self, params: Any) -> dict[str, float | list[float]]:
        """The whole fields the knobs set, in ``params`` (SI, vectors as lists), by field name: what
        :func:`cueing.washout.make_algorithm` and a scenario's ``[cueing.parameters]`` take."""
        return {knob.field: np.asarray(getattr(params, knob.field)).tolist() for knob in self.knobs}


def tune(
    algorithm: str,
    histories: Sequence[MotionHistory],
    geometry: PlatformGeometry,
    budget: int = 100,
    start: Any = None,
) -> TuningResult:
    """Minimise the mean perceived-error cost of ``algorithm`` ("classical" or "optimal") over its
    :data:`KNOBS`, from ``start`` (default: its default parameters), with at most ``budget`` cost
    evaluations (bounded Nelder–Mead on log-scaled knobs). The best never costs more than the start."""
    if algorithm not in ALGORITHMS:
        raise ValueError(f"cannot tune {algorithm!r}; tunable: {', '.join(ALGORITHMS)}")
    if budget < 1:
        raise ValueError(f"tuning budget must be at least 1 evaluation, not {budget}")
    if not histories:
        raise ValueError("tuning needs at least one motion history")
    parameter_class, build = ALGORITHMS[algorithm]
    start = start if start is not None else parameter_class()
    knobs = KNOBS[algorithm]
    low = np.log([k.low for k in knobs])
    span = np.log([k.high for k in knobs]) - low

    def params_at(u: np.ndarray) -> Any:
        params = start
        for knob, value in zip(knobs, np.exp(low + np.clip(u, 0.0, 1.0) * span), strict=True):
            params = knob.set(params, float(value))
        return params

    stage = SafetyStage(geometry)
    for history in histories:
        stage.limits(history.dt_s)  # a platform the safety stage refuses at this rate: say so now

    def costs_of(params: Any) -> tuple[list[float], int]:
        try:
            algorithm = build(params)  # immutable: one serves every history, each run has its own state
        except (ValueError, ArithmeticError, np.linalg.LinAlgError):  # a design that fails: no good
            return [float("inf")] * len(histories), 0
        return history_costs(lambda: algorithm, histories, geometry)

    start_costs, start_violations = costs_of(start)
    best = {"cost": float(np.mean(start_costs)), "params": start, "costs": start_costs, "violations": 0}
    evaluations = 1

    def objective(u: np.ndarray) -> float:
        nonlocal evaluations
        params = params_at(u)
        costs, violations = costs_of(params)
        evaluations += 1
        cost = float(np.mean(costs)) if violations == 0 else float("inf")
        if cost < best["cost"]:
            best.update(cost=cost, params=params, costs=costs, violations=violations)
        return cost

    u0 = np.clip([(np.log(k.get(start)) - low[i]) / span[i] for i, k in enumerate(knobs)], 0.0, 1.0)
    if budget > 1:
        minimize(
            objective,
            u0,
            method="Nelder-Mead",
            bounds=[(0.0, 1.0)] * len(knobs),
            options={"maxfev": budget - 1, "initial_simplex": _simplex(u0, 0.15), "xatol": 1e-3},
        )
    return TuningResult(
        algorithm, knobs, start, best["params"], start_costs, best["costs"], start_violations,
        best["violations"] if best["params"] is not start else start_violations, evaluations,
    )  # fmt: skip


def _simplex(u0: np.ndarray, step: float) -> np.ndarray:
    """A start simplex around ``u0``: each coordinate moved by ``step`` toward the middle of [0, 1]."""
    vertices = [u0]
    for i in range(len(u0)):
        vertex = u0.copy()
        vertex[i] += step if u0[i] < 0.5 else -step
        vertices.append(vertex)
    return np.array(vertices)
