"""Engine models: the jet's power-state lag (Stevens & Lewis) and a piston engine with a fixed-pitch
propeller (:class:`FixedPitchPropeller`).

**Jet power state** (Stevens & Lewis, *Aircraft Control and Simulation*, 2nd ed., §3.6, the F-16
engine model): the engine's power level P (percent, 0–100; 50 = military, 100 = maximum
afterburner) follows the commanded power Pc through a first-order lag whose rate depends on the gap
and on crossing the afterburner boundary::

    Pc ≥ 50, P ≥ 50:  Ṗ = 5 (Pc − P)
    Pc ≥ 50, P < 50:  Ṗ = r(60 − P) (60 − P)      (light the burner: aim at 60 until P = 50)
    Pc < 50, P ≥ 50:  Ṗ = 5 (40 − P)              (drop out of burner: aim at 40)
    Pc < 50, P < 50:  Ṗ = r(Pc − P) (Pc − P)
    r(d) = 1.0 for d ≤ 25, 0.1 for d ≥ 50, 1.9 − 0.036 d between (1/s)

The thrust itself comes from the engine's tables at P (for the F-16: ``F16_prop.dml``).
"""

from __future__ import annotations

import bisect
import itertools
import math
from dataclasses import dataclass

from simulator.atmosphere import RHO0_KGPM3


def _rtau(dp: float) -> float:
    if dp <= 25.0:
        return 1.0
    if dp >= 50.0:
        return 0.1
    return 1.9 - 0.036 * dp


def power_rate(power_pct: float, command_pct: float) -> float:
    """Ṗ, percent/s, of the Stevens & Lewis power state at ``power_pct`` commanded to ``command_pct``."""
    if command_pct >= 50.0:
        if power_pct >= 50.0:
            return 5.0 * (command_pct - power_pct)
        gap = 60.0 - power_pct
        return _rtau(gap) * gap
    if power_pct >= 50.0:
        return 5.0 * (40.0 - power_pct)
    gap = command_pct - power_pct
    return _rtau(gap) * gap


GAGG_FERRAR_OFFSET = 0.117
"""Gagg–Ferrar: shaft power at full throttle ∝ (σ − 0.117)/0.883, σ = ρ/ρ0 (unsupercharged piston)."""


def gagg_ferrar_lapse(density_ratio: float) -> float:
    """Full-throttle shaft power of an unsupercharged piston engine relative to sea level, at σ = ρ/ρ0."""
    return (density_ratio - GAGG_FERRAR_OFFSET) / (1.0 - GAGG_FERRAR_OFFSET)


@dataclass(frozen=True)
class FixedPitchPropeller:
    """A piston engine driving a fixed-pitch propeller (SI; rpm as revolutions per second, rps).

    **Engine**: at throttle δt (0..1) and shaft speed n the engine delivers
    ``P = δt · rated_power_w · lapse(σ) · n / rated_rps`` (constant torque at a given throttle, the
    usual first model of a piston engine, with the Gagg–Ferrar lapse :func:`gagg_ferrar_lapse`).

    **Propeller**: thrust ``T = CT(J) ρ n² D⁴`` and absorbed power ``P = CP(J) ρ n³ D⁵``, with the
    advance ratio ``J = V/(n D)`` (V the airspeed along the shaft) and CT, CP tabulated against J,
    linear between the points and held beyond the last.

    **Speed from throttle**: the shaft turns where the engine's power equals the propeller's. With
    ``n = V/(J D)`` this is ``CP(J)/J² = δt k / (ρ V² D³)``, k = rated_power_w · lapse / rated_rps;
    the left side falls with J up to the propeller's windmilling point (the table's smallest CP/J²,
    ``J_max``), so J is found by a search over the table and one quadratic in the segment (exact for
    the piecewise-linear CP, no iteration). Beyond J_max (too little power for the airspeed) the
    propeller is held at J_max. At V = 0 the static balance ``δt k = CP(0) ρ n² D⁵`` gives n.
    """

    diameter_m: float
    rated_power_w: float
    rated_rps: float
    advance_ratio_nd: tuple[float, ...]
    thrust_coefficient_nd: tuple[float, ...]
    power_coefficient_nd: tuple[float, ...]
    thrust_offset_z_m: float = 0.0
    """Thrust line below the CG (body z, m): a nose-up moment z·T."""

    def __post_init__(self) -> None:
        j, ct, cp = self.advance_ratio_nd, self.thrust_coefficient_nd, self.power_coefficient_nd
        for name in ("diameter_m", "rated_power_w", "rated_rps"):
            value = getattr(self, name)
            if not (value > 0.0 and math.isfinite(value)):
                raise ValueError(f"propeller {name} must be positive and finite, got {value!r}")
        if not (len(j) == len(ct) == len(cp) >= 2):
            raise ValueError(
                f"propeller tables need the same number (≥ 2) of J, CT and CP points, "
                f"got {len(j)}, {len(ct)}, {len(cp)}"
            )
        if j[0] != 0.0 or any(b <= a for a, b in itertools.pairwise(j)):
            raise ValueError(f"propeller advance ratios must start at 0 and increase, got {j!r}")
        if any(not (c > 0.0 and math.isfinite(c)) for c in cp):
            raise ValueError(f"propeller power coefficients must be positive, got {cp!r}")
        # CP/J² at the table's points from J[1] to the windmilling point (where CP/J² stops falling)
        g = [cp[i] / (j[i] * j[i]) for i in range(1, len(j))]
        last = next((i for i in range(1, len(g)) if g[i] >= g[i - 1]), len(g))
        object.__setattr__(self, "_g_descending", tuple(g[:last]))
        object.__setattr__(self, "_g_ascending", tuple(g[:last])[::-1])
        object.__setattr__(self, "_k_d5", 1.0 / self.diameter_m**5)
        object.__setattr__(self, "_d3", self.diameter_m**3)
        object.__setattr__(self, "_d4", self.diameter_m**4)

    @property
    def windmill_advance_ratio_nd(self) -> float:
        """J_max: the largest advance ratio the engine can hold (see the class docstring)."""
        return self.advance_ratio_nd[len(self._g_descending)]  # type: ignore[attr-defined]

    def operating_point(
        self, throttle: float, density_kgm3: float, v_axial_mps: float
    ) -> tuple[float, float]:
        """(shaft speed n rps, thrust N) at throttle 0..1, air density (kg/m³) and airspeed along the
        shaft (m/s; negative is taken as 0)."""
        if throttle <= 0.0:
            return 0.0, 0.0
        j_tab, cp_tab = self.advance_ratio_nd, self.power_coefficient_nd
        d = self.diameter_m
        k = throttle * self.rated_power_w * gagg_ferrar_lapse(density_kgm3 / RHO0_KGPM3) / self.rated_rps
        if k <= 0.0:
            return 0.0, 0.0
        v = v_axial_mps if v_axial_mps > 0.0 else 0.0
        if v < 1e-6:
            n = math.sqrt(k * self._k_d5 / (cp_tab[0] * density_kgm3))  # type: ignore[attr-defined]
            return n, self.thrust_coefficient_nd[0] * density_kgm3 * n * n * self._d4  # type: ignore[attr-defined]
        target = k / (density_kgm3 * v * v * self._d3)  # type: ignore[attr-defined]
        g = self._g_descending  # type: ignore[attr-defined]
        # segment i: J[i]..J[i+1] with g(J[i]) ≥ target > g(J[i+1]); g(J[0] = 0) is infinite
        i = len(g) - bisect.bisect_left(self._g_ascending, target)  # type: ignore[attr-defined]
        if i >= len(g):
            jr = j_tab[len(g)]
        else:
            j0, j1 = j_tab[i], j_tab[i + 1]
            b = (cp_tab[i + 1] - cp_tab[i]) / (j1 - j0)
            a = cp_tab[i] - b * j0
            jr = (b + math.sqrt(b * b + 4.0 * target * a)) / (2.0 * target)
        n = v / (jr * d)
        ct = _interp(j_tab, self.thrust_coefficient_nd, jr)
        return n, ct * density_kgm3 * n * n * self._d4  # type: ignore[attr-defined]


def _interp(xs: tuple[float, ...], ys: tuple[float, ...], x: float) -> float:
    """Linear interpolation in a table, held beyond its ends."""
    if x <= xs[0]:
        return ys[0]
    i = bisect.bisect_right(xs, x)
    if i >= len(xs):
        return ys[-1]
    x0, x1 = xs[i - 1], xs[i]
    return ys[i - 1] + (ys[i] - ys[i - 1]) * (x - x0) / (x1 - x0)
