"""Table look-up closures for DAVE-ML functions: gridded (multilinear) and ungridded tables.

Every factory returns a plain Python callable of the independent variables. Gridded tables are
flat lists in row-major order (the last breakpoint set varies fastest, as DAVE-ML stores them) and
are searched with :func:`bisect.bisect_right`; no numpy is touched per call.

Each independent variable carries an :class:`Axis`: its breakpoints, the interval it is clipped to
before the look-up (the ``min``/``max`` attributes; when ``extrapolate`` does not allow a side, that
side is also clipped to the end breakpoint) and its interpolation (``linear``, or ``floor``,
``ceiling``, ``discrete`` = nearest breakpoint). Beyond an end breakpoint, linear interpolation
extrapolates the end segment. A NaN input gives NaN.
"""

from __future__ import annotations

import itertools
import math
from bisect import bisect_right
from collections.abc import Callable, Sequence
from dataclasses import dataclass

INTERPOLATIONS = ("linear", "floor", "ceiling", "discrete")
EXTRAPOLATIONS = ("neither", "min", "max", "both")


@dataclass(frozen=True)
class Axis:
    """One independent variable of a table: where to clip it and how to interpolate along it."""

    low: float
    high: float
    interpolation: str = "linear"


def make_axis(
    breakpoints: Sequence[float] | None,
    minimum: float | None,
    maximum: float | None,
    extrapolate: str,
    interpolation: str,
) -> Axis:
    """The clip interval of an independent variable from its ``independentVarRef`` attributes."""
    low = -math.inf if minimum is None else minimum
    high = math.inf if maximum is None else maximum
    if breakpoints:
        if extrapolate not in ("min", "both"):
            low = max(low, breakpoints[0])
        if extrapolate not in ("max", "both"):
            high = min(high, breakpoints[-1])
    return Axis(low, high, interpolation)


def _locate(bp: Sequence[float], x: float, mode: str) -> tuple[int, float]:
    """Segment index i (bp[i] .. bp[i+1]) and weight t of bp[i+1] for a (clipped) x."""
    n = len(bp)
    if n == 1:
        return 0, 0.0
    i = bisect_right(bp, x) - 1
    i = 0 if i < 0 else (n - 2 if i > n - 2 else i)
    t = (x - bp[i]) / (bp[i + 1] - bp[i])
    if mode == "linear" or t != t:
        return i, t
    if mode == "floor":
        return i, 1.0 if t >= 1.0 else 0.0
    if mode == "ceiling":
        return i, 0.0 if t <= 0.0 else 1.0
    return i, 1.0 if t >= 0.5 else 0.0  # discrete: nearest breakpoint


def gridded(breakpoints: Sequence[Sequence[float]], data: Sequence[float], axes: Sequence[Axis]) -> Callable:
    """Callable ``f(x1, ..., xn)`` interpolating the row-major ``data`` over ``breakpoints``."""
    bps = [list(map(float, bp)) for bp in breakpoints]
    values = list(map(float, data))
    lows = [a.low for a in axes]
    highs = [a.high for a in axes]
    modes = [a.interpolation for a in axes]
    linear = all(m == "linear" for m in modes) and all(len(bp) > 1 for bp in bps)
    if linear and len(bps) == 1:
        return _linear_1d(bps[0], values, lows[0], highs[0])
    if linear and len(bps) == 2:
        return _linear_2d(bps[0], bps[1], values, lows, highs)
    strides = [1] * len(bps)
    for k in range(len(bps) - 2, -1, -1):
        strides[k] = strides[k + 1] * len(bps[k + 1])
    dims = range(len(bps))

    def table(*xs: float) -> float:
        located = []
        for k in dims:
            x = xs[k]
            x = lows[k] if x < lows[k] else (highs[k] if x > highs[k] else x)
            located.append(_locate(bps[k], x, modes[k]))
        total = 0.0
        for corner in range(1 << len(bps)):
            weight, index = 1.0, 0
            for k in dims:
                i, t = located[k]
                if corner >> k & 1:
                    if len(bps[k]) == 1:
                        weight = 0.0
                        break
                    weight *= t
                    index += (i + 1) * strides[k]
                else:
                    weight *= 1.0 - t
                    index += i * strides[k]
            if weight != 0.0 or weight != weight:
                total += weight * values[index]
        return total

    return table


def _linear_1d(bp: list[float], v: list[float], low: float, high: float) -> Callable[[float], float]:
    last = len(bp) - 2

    def table(x: float) -> float:
        x = low if x < low else (high if x > high else x)
        i = bisect_right(bp, x) - 1
        i = 0 if i < 0 else (last if i > last else i)
        b0 = bp[i]
        v0 = v[i]
        return v0 + (x - b0) / (bp[i + 1] - b0) * (v[i + 1] - v0)

    return table


def _linear_2d(
    bp1: list[float], bp2: list[float], v: list[float], lows: list[float], highs: list[float]
) -> Callable[[float, float], float]:
    last1, last2, n2 = len(bp1) - 2, len(bp2) - 2, len(bp2)
    low1, low2, high1, high2 = lows[0], lows[1], highs[0], highs[1]

    def table(x: float, y: float) -> float:
        x = low1 if x < low1 else (high1 if x > high1 else x)
        y = low2 if y < low2 else (high2 if y > high2 else y)
        i = bisect_right(bp1, x) - 1
        i = 0 if i < 0 else (last1 if i > last1 else i)
        j = bisect_right(bp2, y) - 1
        j = 0 if j < 0 else (last2 if j > last2 else j)
        b = bp1[i]
        t = (x - b) / (bp1[i + 1] - b)
        b = bp2[j]
        s = (y - b) / (bp2[j + 1] - b)
        k = i * n2 + j
        a0 = v[k] + s * (v[k + 1] - v[k])
        k += n2
        a1 = v[k] + s * (v[k + 1] - v[k])
        return a0 + t * (a1 - a0)

    return table


def ungridded(points: Sequence[Sequence[float]], values: Sequence[float], axes: Sequence[Axis]) -> Callable:
    """Callable over scattered points: piecewise linear in 1-D; in n-D linear on the Delaunay
    triangulation of the points, and the nearest point's value outside their convex hull."""
    if len(axes) == 1:
        order = sorted(range(len(values)), key=lambda k: points[k][0])
        bp = [float(points[k][0]) for k in order]
        if any(b1 <= b0 for b0, b1 in itertools.pairwise(bp)):
            raise ValueError("repeated independent value in a one-dimensional ungridded table")
        return _linear_1d(bp, [float(values[k]) for k in order], axes[0].low, axes[0].high)
    import numpy as np  # only at build time
    from scipy.interpolate import LinearNDInterpolator, NearestNDInterpolator

    pts = np.asarray(points, dtype=float)
    vals = np.asarray(values, dtype=float)
    inside = LinearNDInterpolator(pts, vals)
    nearest = NearestNDInterpolator(pts, vals)
    lows = [a.low for a in axes]
    highs = [a.high for a in axes]

    def table(*xs: float) -> float:
        x = [min(max(v, lo), hi) for v, lo, hi in zip(xs, lows, highs, strict=True)]
        value = float(inside(x)[0])
        return value if value == value else float(nearest(x)[0])

    return table


def check_breakpoints(bp: Sequence[float]) -> str | None:
    """A problem with a breakpoint set (empty, non-finite, not strictly increasing), or None."""
    if not bp:
        return "no breakpoint values"
    if not all(math.isfinite(b) for b in bp):
        return "non-finite breakpoint"
    if any(b1 <= b0 for b0, b1 in itertools.pairwise(bp)):
        return "breakpoints are not strictly increasing"
    return None
