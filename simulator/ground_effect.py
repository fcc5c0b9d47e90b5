"""Ground effect of a derivative model: lift up and induced drag down near the ground, as JSBSim models it.

JSBSim's aircraft (its c172p among them) multiply the lift due to angle of attack (CLwbh, and the
flaps') by kCLge and the drag due to angle of attack (CDwbh) by kCDge, two tables of h/b: the height
of the aerodynamic reference point above the ground over the wing span (``aero/h_b-mac-ft``; the
reference point's height is the CG's above the ground less its body position rotated into local axes,
z down). Our derivative model does the same to its CL0 + CLα·α and to the drag K·CL² of the CL
without ground effect (``simulator/airframe.py``); beyond the table's last height the factors are its
last values (1: no effect). The tables and the reference point come from the aircraft file's
``[ground_effect]`` (``simulator/data/aircraft/c172.toml``: JSBSim's c172p).
"""

from __future__ import annotations

import bisect
import itertools
import math
from dataclasses import dataclass

from simulator.gear import point_height_m
from simulator.rigid_body import Vec3


@dataclass(frozen=True)
class GroundEffect:
    """Lift and drag factors against h/b (piecewise linear, ``height_over_span_nd`` increasing from ≥ 0)
    and the aerodynamic reference point in body axes about the CG (FRD, m) whose height they take."""

    height_over_span_nd: tuple[float, ...]
    lift_factor_nd: tuple[float, ...]
    drag_factor_nd: tuple[float, ...]
    reference_point_body_m: Vec3 = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        h, kl, kd = self.height_over_span_nd, self.lift_factor_nd, self.drag_factor_nd
        if not (len(h) == len(kl) == len(kd) >= 2):
            raise ValueError("ground effect tables need the same length, at least 2")
        values = (*h, *kl, *kd, *self.reference_point_body_m)
        if not all(math.isfinite(v) for v in values):
            raise ValueError("ground effect tables and reference point must be finite numbers")
        if h[0] < 0.0 or any(b <= a for a, b in itertools.pairwise(h)):
            raise ValueError(f"ground effect heights must start at >= 0 and increase, got {list(h)}")
        if min(kl) <= 0.0 or min(kd) <= 0.0:
            raise ValueError("ground effect factors must be positive")

    @property
    def reach_nd(self) -> float:
        """The table's last h/b, beyond which the factors no longer change."""
        return self.height_over_span_nd[-1]

    def factors(self, height_over_span: float) -> tuple[float, float]:
        """(lift factor, drag factor) at ``height_over_span`` (h/b), clamped to the table's ends."""
        h = self.height_over_span_nd
        if not height_over_span > h[0]:  # NaN, or at or below the first point
            return self.lift_factor_nd[0], self.drag_factor_nd[0]
        if height_over_span >= h[-1]:
            return self.lift_factor_nd[-1], self.drag_factor_nd[-1]
        i = bisect.bisect_right(h, height_over_span) - 1
        f = (height_over_span - h[i]) / (h[i + 1] - h[i])
        kl, kd = self.lift_factor_nd, self.drag_factor_nd
        return kl[i] + f * (kl[i + 1] - kl[i]), kd[i] + f * (kd[i + 1] - kd[i])


GROUND_EFFECT_SOURCE = (
    "hb = point_height_m(xa, ge_point) / b",
    "if hb < ge_reach:",
    "    kcl, kcd = ge_factors(hb)",
    "else:",
    "    kcl, kcd = ge_far",
)
"""Source lines setting ``kcl``, ``kcd`` (lift and drag factors) from the air-relative state ``xa``
(position and attitude: the air's motion does not move the ground) and the span ``b``; globals from
:func:`ground_effect_namespace`."""


def ground_effect_namespace(effect: GroundEffect) -> dict[str, object]:
    """The globals of :data:`GROUND_EFFECT_SOURCE` for ``effect``."""
    return {
        "point_height_m": point_height_m,
        "ge_point": effect.reference_point_body_m,
        "ge_reach": effect.reach_nd,
        "ge_factors": effect.factors,
        "ge_far": effect.factors(effect.reach_nd),
    }
