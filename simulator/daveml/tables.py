"""Gridded and ungridded DAVE-ML tables: inline code for linear grids, closures for the rest.

A gridded table whose every axis interpolates linearly over two or more breakpoints becomes a
:class:`LinearGrid`, which :meth:`simulator.daveml.model.DaveMLModel.compile` writes into the
generated code: each (breakpoint set, input, clip interval) is located once per evaluation
(:func:`locate_source`, :func:`bisect.bisect_right`), and every table over the same located axes reads
its cell's precomputed values and differences from one shared tuple (:func:`interpolation_source`).
The arithmetic is the same, operation for operation, as interpolating from the raw data. Any other
table is a plain Python callable of the independent variables (:func:`gridded`, :func:`ungridded`).
Gridded data are row-major (the last breakpoint set varies fastest, as DAVE-ML stores them).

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


@dataclass(frozen=True)
class LinearGrid:
    """A gridded table, linear along every axis, laid out for inline interpolation.

    ``segments[k]`` holds, per segment of axis k, its lower breakpoint and width. ``cells[m]`` holds,
    for the m-th cell (segment indices row-major), the value at the cell's lower end of the last axis
    and the difference to its upper end, for each corner of the other axes (row-major, lower first):
    ``(v, dv, v', dv', ...)``, ``2**n`` numbers for n axes.
    """

    breakpoints: tuple[tuple[float, ...], ...]
    axes: tuple[Axis, ...]
    segments: tuple[tuple[tuple[float, float], ...], ...]
    cells: tuple[tuple[float, ...], ...]


def linear_grid(
    breakpoints: Sequence[Sequence[float]], data: Sequence[float], axes: Sequence[Axis]
) -> LinearGrid | None:
    """The :class:`LinearGrid` of row-major ``data``, or None unless every axis is linear with two or
    more breakpoints (those tables are :func:`gridded` closures)."""
    bps = tuple(tuple(map(float, bp)) for bp in breakpoints)
    if any(a.interpolation != "linear" for a in axes) or any(len(bp) < 2 for bp in bps):
        return None
    values = list(map(float, data))
    strides = [math.prod(len(bp) for bp in bps[k + 1 :]) for k in range(len(bps))]
    corners = list(itertools.product((0, 1), repeat=len(bps) - 1))
    cells = []
    for cell in itertools.product(*(range(len(bp) - 1) for bp in bps)):
        coefficients: list[float] = []
        for corner in corners:
            base = sum((i + c) * stride for i, c, stride in zip(cell, corner, strides, strict=False))
            base += cell[-1]
            coefficients += (values[base], values[base + 1] - values[base])
        cells.append(tuple(coefficients))
    segments = tuple(tuple((b0, b1 - b0) for b0, b1 in itertools.pairwise(bp)) for bp in bps)
    return LinearGrid(bps, tuple(axes), segments, tuple(cells))


def locate_source(x: str, axis: Axis, breakpoints: Sequence[float], names: tuple[str, str, str, str]) -> str:
    """Python statements (one line) locating the input named ``x`` on an axis of ``breakpoints``
    clipped to ``axis``. ``names`` = (breakpoint list, its :attr:`LinearGrid.segments`, segment index,
    weight): the list names are looked up in the generated code's namespace (with ``_bisect`` =
    :func:`bisect.bisect_right`); the index and weight (of the segment's upper breakpoint) are set."""
    bp, segments, i, t = names
    clipped = x
    if axis.high < math.inf:
        clipped = f"{axis.high!r} if {x} > {axis.high!r} else {x}"
    if axis.low > -math.inf:
        clipped = f"{axis.low!r} if {x} < {axis.low!r} else ({clipped})"
    last = len(breakpoints) - 2
    # bisect gives -1 below the first breakpoint (when extrapolating), and n - 1 from the last one up
    # and for NaN (whose weight is then NaN)
    index = f"({last} if {i} > {last} else {i})"
    if not axis.low >= breakpoints[0]:
        index = f"0 if {i} < 0 else {index}"
    return (
        f"_x = {clipped}; {i} = _bisect({bp}, _x) - 1; {i} = {index}; "
        f"_b, _h = {segments}[{i}]; {t} = (_x - _b) / _h"
    )


def interpolation_source(
    coefficients: Sequence[str], weights: Sequence[str], temporary: Callable[[], str]
) -> tuple[list[str], str]:
    """(statements, expression) interpolating a :class:`LinearGrid` cell whose numbers are named
    ``coefficients`` at the axes' ``weights``; ``temporary()`` gives a fresh local name.

    Along the last axis ``v + t dv``, then pairwise ``a + t (b - a)`` axis by axis towards the first:
    the arithmetic of :func:`gridded` for one and two axes, exactly."""
    last = weights[-1]
    values = [f"{v} + {last} * {dv}" for v, dv in zip(coefficients[::2], coefficients[1::2], strict=True)]
    lines: list[str] = []
    for weight in reversed(weights[:-1]):
        names = []
        for value in values:
            names.append(temporary())
            lines.append(f"{names[-1]} = {value}")
        values = [f"{a} + {weight} * ({b} - {a})" for a, b in zip(names[::2], names[1::2], strict=True)]
    return lines, values[0]


def gridded(breakpoints: Sequence[Sequence[float]], data: Sequence[float], axes: Sequence[Axis]) -> Callable:
    """Callable ``f(x1, ..., xn)`` interpolating the row-major ``data`` over ``breakpoints`` with each
    axis's own interpolation (linear tables are better compiled from :func:`linear_grid`)."""
    bps = [list(map(float, bp)) for bp in breakpoints]
    values = list(map(float, data))
    lows = [a.low for a in axes]
    highs = [a.high for a in axes]
    modes = [a.interpolation for a in axes]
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


def sorted_points(
    points: Sequence[Sequence[float]], values: Sequence[float]
) -> tuple[list[float], list[float]]:
    """(breakpoints, values) of a one-dimensional ungridded table, in increasing order; ValueError
    for a repeated independent value."""
    order = sorted(range(len(values)), key=lambda k: points[k][0])
    bp = [float(points[k][0]) for k in order]
    if any(b1 <= b0 for b0, b1 in itertools.pairwise(bp)):
        raise ValueError("repeated independent value in a one-dimensional ungridded table")
    return bp, [float(values[k]) for k in order]


def ungridded(points: Sequence[Sequence[float]], values: Sequence[float], axes: Sequence[Axis]) -> Callable:
    """Callable over scattered points in two or more dimensions: linear on the Delaunay triangulation
    of the points, and the nearest point's value outside their convex hull (one dimension is a
    :func:`linear_grid` over :func:`sorted_points`)."""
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
