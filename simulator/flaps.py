"""Trailing-edge flaps of a derivative model: the lift, drag and pitching moment they add, as JSBSim's
aircraft model them, at a deflection set for the run (the aircraft's configuration).

JSBSim's c172p adds to its lift CLDf(δf) (times kCLge near the ground), to its drag CDDf(δf) (times
kCDge) and the drag due to lift CDwbh(α, δf), and to its pitching moment Cmdf(δf) about its
aerodynamic reference point (ARP). Its CDwbh(α, δf) is the parabola K·CL² of the whole lift, the flaps'
included (within 0.0007 over α −0.09..0.17 rad and δf 0–30°: 0.0299 against K·0.60² = 0.0306 at α = 0,
30°), so our model's drag K·CL² of the CL that includes the flaps' lift is JSBSim's. At the flaps'
position δf (:meth:`Flaps.increments`, which ``simulator/airframe.py`` adds):

* CL0 gains ΔCL(δf) (with CLα·α it is the lift ground effect multiplies);
* the drag gains ΔCD(δf), which ground effect multiplies as it does K·CL²;
* Cm0 gains Cmdf(δf), about the model's moment reference point (the c172's is JSBSim's ARP): the
  extra lift and drag act there with the rest of the aerodynamic force, and the airframe moves them
  to the CG in body axes (:mod:`simulator.airframe`). The extra lift's forward component at α (0.55 m
  above the CG) and the extra induced drag's nearly cancel: on the C172 at 30° the flaps change the
  moment's slope by −0.012/rad between α = 0 and 8°, as JSBSim's (tests/simulator/test_c172.py).

**In flight** the flaps move: the run starts with them at its configuration and the pilot's flap lever
(``PilotInput.flaps_deg``, a script's ``flaps`` axis, the cockpit's flap keys) commands them; the sim
moves them as JSBSim's kinematic component moves the c172p's (:meth:`Flaps.moved`: from setting to
setting at the rate of the segment they are in, ``transit_s`` per segment: 0-10° in 2 s, then 1 s per
10°) and gives their position to the airframe in ``Controls.flap_rad``, where the generated forces
compute these increments from it each evaluation (:meth:`Flaps.coefficients`). ``Controls.flap_rad``
None (trim, linearisation, an autopilot's output before the sim adds the flaps) is the model's own
deflection, ``flap_rad``.

The lateral derivatives CYβ, CYp, CYr and Clr change with the flaps too where the file gives their
tables (JSBSim's c172p interpolates them between 0 and 30°). Left out: the flaps' change of the stall
(its CLwbh(α) does not depend on them either), and flap loads
(no blow-up or overspeed limit: they go where the lever puts them at any airspeed).
"""

from __future__ import annotations

import argparse
import bisect
import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from simulator.aircraft import AircraftModel


LATERAL_TABLES = ("side_force_beta_per_rad", "side_force_phat_nd", "side_force_rhat_nd", "roll_rhat_nd")
"""The optional lateral tables of :class:`Flaps` (and of an aircraft file's ``[flaps]``)."""


@dataclass(frozen=True)
class Flaps:
    """Increments against the flap deflection (piecewise linear in ``deflection_rad``, increasing from 0):
    lift ΔCL, drag ΔCD and pitching moment ΔCm about the model's moment reference point; ``transit_s``:
    the time the flaps take from the previous setting to each (s; the first 0; JSBSim's kinematic
    traverse, a time of 0: at once); optionally the lateral derivatives' changes ΔCYβ (per rad), ΔCYp,
    ΔCYr and ΔClr (per unit p̂, r̂), all zero where not given."""

    deflection_rad: tuple[float, ...]
    lift_nd: tuple[float, ...]
    drag_nd: tuple[float, ...]
    pitch_moment_nd: tuple[float, ...]
    transit_s: tuple[float, ...]
    side_force_beta_per_rad: tuple[float, ...] = ()
    side_force_phat_nd: tuple[float, ...] = ()
    side_force_rhat_nd: tuple[float, ...] = ()
    roll_rhat_nd: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        d = self.deflection_rad
        for name in LATERAL_TABLES:  # not given: no change
            if not getattr(self, name):
                object.__setattr__(self, name, (0.0,) * len(d))
        tables = (self.lift_nd, self.drag_nd, self.pitch_moment_nd, self.transit_s, *self._lateral())
        if not all(len(t) == len(d) for t in tables) or len(d) < 2:
            raise ValueError("flap tables need the same length, at least 2")
        if not all(math.isfinite(v) for v in (*d, *itertools.chain(*tables))):
            raise ValueError("flap tables must be finite numbers")
        if d[0] != 0.0 or any(b <= a for a, b in itertools.pairwise(d)):
            raise ValueError(f"flap deflections must start at 0 and increase, got {list(d)}")
        if self.transit_s[0] != 0.0 or min(self.transit_s) < 0.0:
            raise ValueError(f"flap transit times must start at 0 and be >= 0 s, got {list(self.transit_s)}")

    @property
    def max_rad(self) -> float:
        """Full flap, rad."""
        return self.deflection_rad[-1]

    def check(self, deflection_rad: float) -> None:
        """ValueError for a deflection outside 0..full flap (rad)."""
        if not 0.0 <= deflection_rad <= self.max_rad:
            raise ValueError(
                f"flap deflection {math.degrees(deflection_rad):g} deg is outside "
                f"0-{math.degrees(self.max_rad):g} deg"
            )

    def _lateral(self) -> tuple[tuple[float, ...], ...]:
        return tuple(getattr(self, name) for name in LATERAL_TABLES)

    def _interpolated(
        self, tables: tuple[tuple[float, ...], ...], deflection_rad: float
    ) -> tuple[float, ...]:
        """The ``tables`` at ``deflection_rad``, linear between settings; ValueError outside 0..full flap."""
        self.check(deflection_rad)
        d = self.deflection_rad
        i = min(bisect.bisect_right(d, deflection_rad) - 1, len(d) - 2)
        f = (deflection_rad - d[i]) / (d[i + 1] - d[i])
        return tuple(t[i] + f * (t[i + 1] - t[i]) for t in tables)

    def increments(self, deflection_rad: float) -> tuple[float, float, float]:
        """(ΔCL, ΔCD, ΔCm) at ``deflection_rad`` (module doc); ValueError outside 0..full flap."""
        longitudinal = (self.lift_nd, self.drag_nd, self.pitch_moment_nd)
        lift, drag, moment = self._interpolated(longitudinal, deflection_rad)
        return lift, drag, moment

    def lateral_increments(self, deflection_rad: float) -> tuple[float, float, float, float]:
        """(ΔCYβ, ΔCYp, ΔCYr, ΔClr) at ``deflection_rad``; ValueError outside 0..full flap."""
        cyb, cyp, cyr, clr = self._interpolated(self._lateral(), deflection_rad)
        return cyb, cyp, cyr, clr

    def coefficients(
        self, cl0: float, cm0: float, lateral: tuple[float, float, float, float]
    ) -> Callable[[float], tuple[float, ...]]:
        """``f(deflection_rad) -> (CL0, CDf, Cm0, CYβ, CYp, CYr, Clr)`` of a model whose flaps-up CL0, Cm0
        and ``lateral`` (CYβ, CYp, CYr, Clr) these are: the coefficients the generated forces fly with at
        the flaps' position (limited to 0..full flap; NaN gives NaN, as the airframe's other inputs do).
        The last position's are kept: the flaps stand still most of a run."""
        full, last = self.max_rad, [(math.nan, (math.nan,) * 7)]  # one tuple: read and written whole

        def at(deflection_rad: float) -> tuple[float, ...]:
            kept, values = last[0]
            if deflection_rad == kept:
                return values
            if deflection_rad != deflection_rad:
                return (math.nan,) * 7
            position = 0.0 if deflection_rad < 0.0 else (full if deflection_rad > full else deflection_rad)
            lift, drag, moment = self.increments(position)
            changes = self.lateral_increments(position)
            values = (cl0 + lift, drag, cm0 + moment, *(a + b for a, b in zip(lateral, changes, strict=True)))
            last[0] = (deflection_rad, values)
            return values

        return at

    def moved(self, position_rad: float, lever_rad: float, dt_s: float) -> float:
        """The flaps' position after ``dt_s`` s from ``position_rad`` with the lever at ``lever_rad``
        (limited to 0..full flap): towards the lever at the rate of the segment between two settings
        the flaps are in (its span over its ``transit_s``; a transit of 0 gets there at once), through
        as many segments as the step reaches. JSBSim's ``FGKinematic`` (without ``noscale``, its input
        0..1 times full flap) step for step."""
        d, times = self.deflection_rad, self.transit_s
        target = min(max(lever_rad, 0.0), self.max_rad)
        out, left = position_rad, dt_s
        while left > 0.0 and out != target:
            i = 1
            while i < len(d) - 1 and (d[i] < out if target < out else d[i] <= out):
                i += 1
            if times[i] <= 0.0:
                return target
            rate = (d[i] - d[i - 1]) / times[i]
            segment_end = min(max(target, d[i - 1]), d[i])
            needed = abs(segment_end - out) / rate
            if left < needed:
                return out + (left * rate if out < target else -left * rate)
            out, left = segment_end, left - needed
        return out


def flaps_of(model: AircraftModel) -> Flaps | None:
    """``model``'s flaps, None for an aircraft without them (a DAVE-ML aircraft has none)."""
    return getattr(model, "flaps", None)


def configured(model: AircraftModel, flap_deg: float) -> AircraftModel:
    """``model`` with its flaps at ``flap_deg`` (deg, the run's configuration); ``model`` itself at 0.
    ValueError naming the aircraft for flaps it does not have or a deflection outside its range."""
    if not math.isfinite(flap_deg):
        raise ValueError(f"flap deflection must be a number of degrees, got {flap_deg!r}")
    if flap_deg == 0.0:
        return model
    flaps = flaps_of(model)
    if flaps is None:
        raise ValueError(f"{model.name} has no flaps (its aircraft file has no [flaps])")
    try:
        flaps.check(math.radians(flap_deg))
    except ValueError as error:
        raise ValueError(f"{model.name}: {error}") from None
    return replace(model, flap_rad=math.radians(flap_deg))


def add_flaps_argument(parser: argparse.ArgumentParser) -> None:
    """``--flaps DEG``, the run's or the trim's flaps (checked by :func:`configured`)."""
    parser.add_argument(
        "--flaps",
        type=float,
        default=0.0,
        metavar="DEG",
        help="flap deflection, deg (default 0: up; an aircraft with [flaps], e.g. c172 0-30)",
    )


def flap_deg(model: AircraftModel) -> float:
    """The flaps' deflection ``model`` flies at, deg (0 for a model without flaps)."""
    return round(math.degrees(getattr(model, "flap_rad", 0.0)), 9)  # the degrees it was set in


def describe(model: AircraftModel) -> str:
    """``model``'s name, and its flaps when they are down (e.g. "Cessna 172P, flaps 30°")."""
    deg = flap_deg(model)
    return model.name if deg == 0.0 else f"{model.name}, flaps {deg:g}°"
