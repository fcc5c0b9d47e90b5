"""Cueing metrics: aircraft vs platform motion, raw and perceived; false cues; workspace; limits; delay.

Per REFERENCES (metrics in use): RMS error and Pearson correlation of specific force and angular rate
between aircraft and platform, raw and through the vestibular models (:mod:`pilot_models.vestibular`);
false cues = wrong-sign perceived platform motion above the perception threshold; workspace use; limit
hits; delay = the lag of the cross-correlation peak.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from cueing.experiment import CueingRun
from cueing.manoeuvres import MotionHistory
from cueing.platform import PlatformGeometry
from pilot_models.vestibular import (
    ANGULAR_RATE_THRESHOLD_RADPS,
    CANALS,
    SPECIFIC_FORCE_THRESHOLD_MPS2,
    canal_transfer_function,
    otolith_transfer_function,
    perceived_angular_rate,
    perceived_specific_force,
    perception_gain,
)

Array = NDArray[np.float64]


def rms_error(reference: ArrayLike, actual: ArrayLike) -> Array:
    """Root-mean-square of ``actual − reference`` per column."""
    diff = np.asarray(actual, dtype=float) - np.asarray(reference, dtype=float)
    return np.sqrt(np.mean(diff * diff, axis=0))


def correlation(reference: ArrayLike, actual: ArrayLike) -> Array:
    """Pearson correlation per column; 0 where either signal is constant (no shape to compare)."""
    a = np.asarray(reference, dtype=float)
    b = np.asarray(actual, dtype=float)
    a = a - a.mean(axis=0)
    b = b - b.mean(axis=0)
    denominator = np.sqrt(np.sum(a * a, axis=0) * np.sum(b * b, axis=0))
    safe = np.where(denominator > 1e-300, denominator, 1.0)
    return np.where(denominator > 1e-300, np.sum(a * b, axis=0) / safe, 0.0)


def false_cues(perceived_reference: ArrayLike, perceived_actual: ArrayLike, threshold: ArrayLike) -> Array:
    """Samples per column where the platform's perceived motion is above ``threshold`` and of the
    opposite sign to the aircraft's (or the aircraft's is below threshold: a cue of nothing)."""
    ref = np.asarray(perceived_reference, dtype=float)
    act = np.asarray(perceived_actual, dtype=float)
    thr = np.asarray(threshold, dtype=float)
    felt = np.abs(act) > thr
    wrong = (np.sign(act) != np.sign(ref)) | (np.abs(ref) <= thr)
    return np.count_nonzero(felt & wrong, axis=0)


def delay_s(reference: ArrayLike, actual: ArrayLike, dt_s: float, max_lag_s: float = 1.0) -> float:
    """Lag (s, > 0 when ``actual`` trails) maximising the correlation of two 1-D signals over their
    overlap (Pearson per lag, so shorter overlaps at long lags are not penalised) within ±``max_lag_s``;
    NaN when no lag correlates positively (e.g. a platform that does not move) or the best is at the
    end of the search (the correlation still rising beyond it: no delay measured, as for a washed-out
    sustained acceleration, whose cue only ever trails it)."""
    a = np.asarray(reference, dtype=float)
    b = np.asarray(actual, dtype=float)
    max_lag = min(round(max_lag_s / dt_s), len(a) // 2)
    lags = np.arange(-max_lag, max_lag + 1)
    n = len(a)
    scores = [
        correlation(a[max(0, -lag) : n - max(0, lag), None], b[max(0, lag) : n - max(0, -lag), None])[0]
        for lag in lags
    ]
    best = int(np.argmax(scores))
    if scores[best] <= 0.0 or best in (0, len(lags) - 1):
        return float("nan")
    return float(lags[best] * dt_s)


def workspace_use(leg_lengths_m: ArrayLike, geometry: PlatformGeometry) -> float:
    """Largest leg excursion from neutral as a fraction of the stroke available on that side (0..1)."""
    legs = np.asarray(leg_lengths_m, dtype=float)
    neutral = geometry.neutral_leg_length_m
    up = (legs.max() - neutral) / (geometry.leg_length_max_m - neutral)
    down = (neutral - legs.min()) / (neutral - geometry.leg_length_min_m)
    return float(max(up, down, 0.0))


@dataclass(frozen=True)
class CueingScores:
    """Scores of one cueing run; 3-vectors per body axis (x, y, z / roll, pitch, yaw), SI units."""

    manoeuvre: str
    algorithm: str
    rms_specific_force_error_mps2: Array
    correlation_specific_force: Array
    rms_angular_rate_error_radps: Array
    correlation_angular_rate: Array
    perceived_rms_specific_force_error_mps2: Array
    perceived_correlation_specific_force: Array
    perceived_rms_angular_rate_error_radps: Array
    perceived_correlation_angular_rate: Array
    false_cues_specific_force: Array
    false_cues_angular_rate: Array
    workspace_use: float
    limit_hits: int
    envelope_violations: int
    delay_s: float

    @property
    def perceived_specific_force_error_mps2(self) -> float:
        """Norm over axes of the perceived specific-force RMS error: one figure for tables."""
        return float(np.linalg.norm(self.perceived_rms_specific_force_error_mps2))

    @property
    def perceived_angular_rate_error_radps(self) -> float:
        """Norm over axes of the perceived angular-rate RMS error: one figure for tables."""
        return float(np.linalg.norm(self.perceived_rms_angular_rate_error_radps))

    def as_dict(self) -> dict:
        """Plain Python values (lists, floats, ints), e.g. for JSON."""
        return {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in asdict(self).items()}


def score(history: MotionHistory, run: CueingRun, geometry: PlatformGeometry) -> CueingScores:
    """All the metrics of ``run`` against the aircraft motion ``history``."""
    dt = history.dt_s
    f_a, w_a = history.specific_force_body_mps2, history.omega_body_radps
    f_p, w_p = run.platform_specific_force_mps2, run.platform_omega_radps
    pf_a, pf_p = perceived_specific_force(f_a, dt), perceived_specific_force(f_p, dt)
    pw_a, pw_p = perceived_angular_rate(w_a, dt), perceived_angular_rate(w_p, dt)
    # the strongest aircraft stimulus sets the delay (specific-force deviation or rate, in threshold units)
    deviations = np.hstack(
        [(f_a - f_a[0]) / SPECIFIC_FORCE_THRESHOLD_MPS2, w_a / ANGULAR_RATE_THRESHOLD_RADPS]
    )
    platform = np.hstack([(f_p - f_p[0]) / SPECIFIC_FORCE_THRESHOLD_MPS2, w_p / ANGULAR_RATE_THRESHOLD_RADPS])
    channel = int(np.argmax(np.std(deviations, axis=0)))
    # thresholds are in stimulus units: scale them by each model's mid-band gain to compare perceived values
    force_threshold = perception_gain(*otolith_transfer_function()) * SPECIFIC_FORCE_THRESHOLD_MPS2
    rate_threshold = (
        np.array([perception_gain(*canal_transfer_function(c)) for c in CANALS])
        * ANGULAR_RATE_THRESHOLD_RADPS
    )
    return CueingScores(
        manoeuvre=history.name,
        algorithm=run.algorithm,
        rms_specific_force_error_mps2=rms_error(f_a, f_p),
        correlation_specific_force=correlation(f_a, f_p),
        rms_angular_rate_error_radps=rms_error(w_a, w_p),
        correlation_angular_rate=correlation(w_a, w_p),
        perceived_rms_specific_force_error_mps2=rms_error(pf_a, pf_p),
        perceived_correlation_specific_force=correlation(pf_a, pf_p),
        perceived_rms_angular_rate_error_radps=rms_error(pw_a, pw_p),
        perceived_correlation_angular_rate=correlation(pw_a, pw_p),
        false_cues_specific_force=false_cues(pf_a - pf_a[0], pf_p - pf_p[0], force_threshold),
        false_cues_angular_rate=false_cues(pw_a, pw_p, rate_threshold),
        workspace_use=workspace_use(run.leg_lengths_m, geometry),
        limit_hits=run.limit_hits,
        envelope_violations=run.envelope_violations,
        delay_s=delay_s(deviations[:, channel], platform[:, channel], dt),
    )
