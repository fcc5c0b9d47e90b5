"""Rate derivatives that vary with the angle of attack: an aircraft file's ``[aero_by_alpha]``.

JSBSim's c172p gives its CYp, CYr and Clr as tables in α (two breakpoints, 0 and 0.094 rad, linear
between them and held at the end values beyond, as JSBSim's table lookup holds them); a derivative
model's constant is the value at one α only. :class:`AlphaTables` holds such tables for any of the
rate derivatives :data:`TABLED`: piecewise linear in α (rad) through the breakpoints, held beyond the
first and the last. The generated forces (:mod:`simulator.airframe`) add each table's value at the
evaluation's α to the ``[aero]`` constant of the same name, which a file with the table leaves out (it
is then 0), and to the flaps' increment (:mod:`simulator.flaps`) where there is one.
"""

from __future__ import annotations

import bisect
import itertools
import math
from dataclasses import dataclass

TABLED = ("cy_phat_nd", "cy_rhat_nd", "croll_phat_nd", "croll_rhat_nd", "cn_phat_nd", "cn_rhat_nd")
"""The derivative model's coefficients an ``[aero_by_alpha]`` table may give (per unit p̂ or r̂)."""

SOURCE_NAMES = {
    "cy_phat_nd": "cyp",
    "cy_rhat_nd": "cyr",
    "croll_phat_nd": "crp",
    "croll_rhat_nd": "crr",
    "cn_phat_nd": "cnp",
    "cn_rhat_nd": "cnr",
}
"""Each tabled coefficient's name in the generated forces (``simulator.airframe._PARAM_NAMES``)."""


@dataclass(frozen=True)
class AlphaTables:
    """Tables of rate derivatives against the angle of attack ``alpha_rad`` (rad, increasing, at least
    two breakpoints): the coefficients ``names`` (of :data:`TABLED`), each with its values at the
    breakpoints in ``values`` (tuples, so that a model holding them stays hashable)."""

    alpha_rad: tuple[float, ...]
    names: tuple[str, ...]
    values: tuple[tuple[float, ...], ...]

    def __post_init__(self) -> None:
        a = self.alpha_rad
        if len(a) < 2 or any(b <= c for c, b in itertools.pairwise(a)):
            raise ValueError(f"alpha_rad must be at least two increasing angles, got {list(a)}")
        if not self.names or len(self.names) != len(self.values):
            raise ValueError(f"no coefficient given (one or more of {', '.join(TABLED)})")
        for name, column in zip(self.names, self.values, strict=True):
            if name not in TABLED:
                raise ValueError(f"{name!r} cannot be tabled in alpha (one of {', '.join(TABLED)})")
            if len(column) != len(a):
                raise ValueError(f"{name} has {len(column)} values for {len(a)} angles of attack")
        if not all(math.isfinite(v) for v in (*a, *itertools.chain(*self.values))):
            raise ValueError("alpha tables must be finite numbers")

    def at(self, alpha_rad: float) -> dict[str, float]:
        """Each table's value at ``alpha_rad`` (rad): linear between breakpoints, held beyond them."""
        a = self.alpha_rad
        x = min(max(alpha_rad, a[0]), a[-1])
        i = min(bisect.bisect_right(a, x) - 1, len(a) - 2)
        f = (x - a[i]) / (a[i + 1] - a[i])
        return {name: v[i] + f * (v[i + 1] - v[i]) for name, v in zip(self.names, self.values, strict=True)}

    def source(self, alpha: str) -> list[str]:
        """Source lines setting ``<name>_alpha`` (the :data:`SOURCE_NAMES` of the tabled coefficients) to
        the tables' values at the local ``alpha`` (rad), as :meth:`at` computes them (a NaN α gives the
        last breakpoint's values: the airframe's other terms carry the NaN on)."""
        a = self.alpha_rad
        names, columns = [SOURCE_NAMES[name] for name in self.names], self.values
        lines = [f"if {alpha} <= {a[0]!r}:"]
        lines += [f"    {n}_alpha = {c[0]!r}" for n, c in zip(names, columns, strict=True)]
        for i in range(len(a) - 1):
            lines.append(f"elif {alpha} < {a[i + 1]!r}:")
            for n, c in zip(names, columns, strict=True):
                slope = (c[i + 1] - c[i]) / (a[i + 1] - a[i])
                lines.append(f"    {n}_alpha = {c[i]!r} + {slope!r} * ({alpha} - {a[i]!r})")
        lines.append("else:")
        lines += [f"    {n}_alpha = {c[-1]!r}" for n, c in zip(names, columns, strict=True)]
        return lines
