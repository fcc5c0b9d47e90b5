"""Mean wind: steady wind, wind shear with height, and discrete 1 − cos gusts, all in NED (m/s).

Every piece is an immutable description evaluated at a time and a height; a :class:`WindField` sums
them. The airframe takes ``WindField.velocity_ned_mps(t_s, h_agl_m)`` per step (the air's velocity
over the ground, NED) and subtracts it from its own ground velocity to get the air-relative velocity;
turbulence (:mod:`simulator.turbulence`) adds body-axis gusts and gust rates on top.

* Logarithmic shear (MIL-F-8785C §3.7.2.1): ``W(h) = W20 ln(h/z0) / ln(20 ft/z0)`` with the surface
  roughness length z0 (0.15 ft = 0.0457 m for Category C terminal flight, 2 ft otherwise), zero at
  and below z0.
* Power-law shear: ``W(h) = W_ref (h/h_ref)^α`` (α ≈ 1/7 over open terrain).
* Linear shear: ``W(h) = W0 + (dW/dh)(h − h0)``.
* Discrete gust (MIL-F-8785C §3.7.3, as a function of time): ``½ Vm (1 − cos(π t'/T))`` rising over
  T from its start, then held at Vm (``hold=True``, the specification's form) or falling back to zero
  over another T (``hold=False``, the full 1 − cos pulse of the certification rules).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol

from simulator.rigid_body import Vec3

MAX_STEADY_WIND_MPS = 150.0
"""The strongest steady wind a run takes (m/s): above the strongest jet streams, ≈ 110 m/s [recalled];
beyond it a value is a slip of the keyboard, and at 1e9 m/s the aircraft left the atmosphere before it
said so."""


class WindComponent(Protocol):
    def velocity_ned_mps(self, t_s: float, h_agl_m: float) -> Vec3: ...


def _check(name: str, value: float, positive: bool = False) -> None:
    if not math.isfinite(value) or (positive and value <= 0.0):
        raise ValueError(f"wind {name} must be {'positive and ' if positive else ''}finite, got {value!r}")


@dataclass(frozen=True)
class SteadyWind:
    """A uniform, constant wind (the air's velocity, NED, m/s)."""

    v_ned_mps: Vec3

    def velocity_ned_mps(self, t_s: float, h_agl_m: float) -> Vec3:
        return self.v_ned_mps


@dataclass(frozen=True)
class LogarithmicShear:
    """Horizontal wind ``w20_ned_mps`` at 20 ft (6.096 m) above ground, logarithmic in height."""

    w20_ned_mps: Vec3
    roughness_m: float = 0.15 * 0.3048

    def __post_init__(self) -> None:
        _check("roughness_m", self.roughness_m, positive=True)

    def velocity_ned_mps(self, t_s: float, h_agl_m: float) -> Vec3:
        if h_agl_m <= self.roughness_m:
            return (0.0, 0.0, 0.0)
        k = math.log(h_agl_m / self.roughness_m) / math.log(6.096 / self.roughness_m)
        return (k * self.w20_ned_mps[0], k * self.w20_ned_mps[1], k * self.w20_ned_mps[2])


@dataclass(frozen=True)
class PowerLawShear:
    """Wind ``v_ref_ned_mps`` at height ``h_ref_m`` above ground, scaled by ``(h/h_ref)^exponent``."""

    v_ref_ned_mps: Vec3
    h_ref_m: float = 10.0
    exponent: float = 1.0 / 7.0

    def __post_init__(self) -> None:
        _check("h_ref_m", self.h_ref_m, positive=True)
        _check("exponent", self.exponent, positive=True)

    def velocity_ned_mps(self, t_s: float, h_agl_m: float) -> Vec3:
        k = (max(h_agl_m, 0.0) / self.h_ref_m) ** self.exponent
        return (k * self.v_ref_ned_mps[0], k * self.v_ref_ned_mps[1], k * self.v_ref_ned_mps[2])


@dataclass(frozen=True)
class LinearShear:
    """Wind ``v0_ned_mps`` at height ``h0_m`` changing by ``gradient_ned_per_s`` (m/s per m) with height."""

    v0_ned_mps: Vec3
    gradient_ned_per_s: Vec3
    h0_m: float = 0.0

    def velocity_ned_mps(self, t_s: float, h_agl_m: float) -> Vec3:
        dh = h_agl_m - self.h0_m
        v, g = self.v0_ned_mps, self.gradient_ned_per_s
        return (v[0] + g[0] * dh, v[1] + g[1] * dh, v[2] + g[2] * dh)


@dataclass(frozen=True)
class OneMinusCosineGust:
    """A discrete gust of amplitude ``amplitude_ned_mps`` starting at ``start_s`` and rising over
    ``rise_s`` (hold or pulse: see the module docstring)."""

    amplitude_ned_mps: Vec3
    start_s: float
    rise_s: float
    hold: bool = True

    def __post_init__(self) -> None:
        _check("start_s", self.start_s)
        _check("rise_s", self.rise_s, positive=True)

    @classmethod
    def from_length(
        cls, amplitude_ned_mps: Vec3, length_m: float, airspeed_mps: float, start_s: float, hold: bool = True
    ) -> OneMinusCosineGust:
        """The gust of the specification's length dm (m) flown through at ``airspeed_mps``."""
        _check("length_m", length_m, positive=True)
        _check("airspeed_mps", airspeed_mps, positive=True)
        return cls(amplitude_ned_mps, start_s, length_m / airspeed_mps, hold)

    def velocity_ned_mps(self, t_s: float, h_agl_m: float) -> Vec3:
        x = (t_s - self.start_s) / self.rise_s
        if x <= 0.0 or (not self.hold and x >= 2.0):
            k = 0.0
        elif x >= 1.0 and self.hold:
            k = 1.0
        else:
            k = 0.5 * (1.0 - math.cos(math.pi * x))
        a = self.amplitude_ned_mps
        return (k * a[0], k * a[1], k * a[2])


@dataclass(frozen=True)
class WindField:
    """The sum of wind components (any object with ``velocity_ned_mps(t_s, h_agl_m)``)."""

    components: tuple[WindComponent, ...] = field(default=())

    def velocity_ned_mps(self, t_s: float, h_agl_m: float) -> Vec3:
        """The air's velocity (NED, m/s) at sim time ``t_s`` and height above ground ``h_agl_m``."""
        n = e = d = 0.0
        for c in self.components:
            a, b, z = c.velocity_ned_mps(t_s, h_agl_m)
            n += a
            e += b
            d += z
        return (n, e, d)
