"""U.S. Standard Atmosphere 1976 (identical to ISA below 86 km), from -5 km to 86 km geometric.

The model is defined in geopotential altitude ``H`` (m'); the public function takes geometric altitude
``h`` (m above mean sea level) and converts with ``H = r0 h / (r0 + h)``, ``r0 = 6356.766 km``.
Temperature is piecewise linear in ``H`` over seven layers; pressure follows the hydrostatic equation
in each layer (power law where the lapse rate is non-zero, exponential where it is zero). Layer base
pressures are computed once, at import, from the sea-level values. The small molecular-weight
correction above 80 km is not applied (molecular temperature is used throughout; the 1976 standard's
kinetic temperature differs from it by < 0.04 % at 86 km).
"""

from __future__ import annotations

import math
from typing import Final, NamedTuple

R0_M: Final = 6_356_766.0
"""Effective Earth radius for the geometric/geopotential conversion, m."""
G0_MPS2: Final = 9.80665
"""Standard gravity, m/s²."""
R_STAR: Final = 8.31432
"""Universal gas constant as defined by the 1976 standard, J/(mol·K)."""
M0_KGPMOL: Final = 0.0289644
"""Sea-level mean molar mass of air, kg/mol."""
GAMMA: Final = 1.4
"""Ratio of specific heats of air."""
T0_K: Final = 288.15
"""Sea-level temperature, K."""
P0_PA: Final = 101_325.0
"""Sea-level pressure, Pa."""
R_AIR: Final = R_STAR / M0_KGPMOL
"""Specific gas constant of air, J/(kg·K) (≈ 287.053)."""
RHO0_KGPM3: Final = P0_PA / (R_AIR * T0_K)
"""Sea-level density, kg/m³ (≈ 1.2250)."""

H_MIN_M: Final = -5_000.0
"""Lowest geometric altitude accepted, m."""
H_MAX_M: Final = 86_000.0
"""Highest geometric altitude accepted, m."""

_BASES_H_M: Final = (0.0, 11_000.0, 20_000.0, 32_000.0, 47_000.0, 51_000.0, 71_000.0)
"""Geopotential altitude of each layer's base, m' (the top of the last layer is 84 852 m')."""
_LAPSE_K_PER_M: Final = (-0.0065, 0.0, 0.0010, 0.0028, 0.0, -0.0028, -0.0020)
"""Temperature gradient dT/dH of each layer, K/m'."""
_GMR: Final = G0_MPS2 / R_AIR  # g0 M0 / R*, K/m'


def _layer_bases() -> tuple[tuple[float, ...], tuple[float, ...]]:
    """Base temperature (K) and pressure (Pa) of every layer, integrated up from sea level."""
    temps = [T0_K]
    pressures = [P0_PA]
    for i in range(len(_BASES_H_M) - 1):
        t_b, p_b, lapse = temps[i], pressures[i], _LAPSE_K_PER_M[i]
        dh = _BASES_H_M[i + 1] - _BASES_H_M[i]
        t_top = t_b + lapse * dh
        if lapse == 0.0:
            p_top = p_b * math.exp(-_GMR * dh / t_b)
        else:
            p_top = p_b * (t_b / t_top) ** (_GMR / lapse)
        temps.append(t_top)
        pressures.append(p_top)
    return tuple(temps), tuple(pressures)


_BASE_T_K, _BASE_P_PA = _layer_bases()
_LAYERS: Final = tuple(zip(_BASES_H_M, _BASE_T_K, _BASE_P_PA, _LAPSE_K_PER_M, strict=True))
"""(base geopotential altitude m', base temperature K, base pressure Pa, lapse K/m') per layer."""


class Atmosphere(NamedTuple):
    """Static air properties at one altitude (SI)."""

    temperature_k: float
    pressure_pa: float
    density_kgm3: float
    speed_of_sound_mps: float


def geopotential_altitude_m(h_m: float) -> float:
    """Geopotential altitude (m') of a geometric altitude ``h_m`` (m above MSL)."""
    return R0_M * h_m / (R0_M + h_m)


def isa(h_m: float) -> Atmosphere:
    """U.S. Standard Atmosphere 1976 at geometric altitude ``h_m`` (m above mean sea level).

    Valid from -5 km to 86 km geometric; below sea level the first layer is extrapolated (as ISA
    does). Raises ValueError for NaN or an altitude outside that range.
    """
    if not (H_MIN_M <= h_m <= H_MAX_M):  # also catches NaN
        raise ValueError(
            f"altitude {h_m!r} m is outside the standard atmosphere's range "
            f"[{H_MIN_M:.0f} m, {H_MAX_M:.0f} m] (geometric)"
        )
    hp = R0_M * h_m / (R0_M + h_m)
    layer = _LAYERS[0]
    for candidate in _LAYERS:
        if hp >= candidate[0]:
            layer = candidate
        else:
            break
    h_b, t_b, p_b, lapse = layer
    if lapse == 0.0:
        t = t_b
        p = p_b * math.exp(-_GMR * (hp - h_b) / t_b)
    else:
        t = t_b + lapse * (hp - h_b)
        p = p_b * (t_b / t) ** (_GMR / lapse)
    return Atmosphere(t, p, p / (R_AIR * t), math.sqrt(GAMMA * R_AIR * t))
