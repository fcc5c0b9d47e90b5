"""U.S. Standard Atmosphere 1976 (identical to ISA below 86 km), from -5 km to 86 km geometric.

The model is defined in geopotential altitude ``H`` (m'); the public function takes geometric altitude
``h`` (m above mean sea level) and converts with ``H = r0 h / (r0 + h)``, ``r0 = 6356.766 km``.
Temperature is piecewise linear in ``H`` over seven layers; pressure follows the hydrostatic equation
in each layer (power law where the lapse rate is non-zero, exponential where it is zero). Layer base
pressures are computed once, at import, from the sea-level values. The small molecular-weight
correction above 80 km is not applied (molecular temperature is used throughout; the 1976 standard's
kinetic temperature differs from it by < 0.04 % at 86 km).

**Non-standard days.** ``isa(h_m, delta_t_k)`` adds a uniform temperature offset ΔT to every layer
(ISA+ΔT) and keeps the sea-level pressure at p0; pressure then follows the hydrostatic equation of the
warmer (or colder) column, so at a given altitude above sea level the pressure of a hot day is higher
than standard. This is JSBSim's convention for ``atmosphere/delta-T`` (the tests hold the two
against each other). Pressure altitude, the altitude at which the *standard* day has that pressure,
then differs from the geometric altitude.

**Airspeeds.** Equivalent airspeed ``EAS = TAS √(ρ/ρ0)``; calibrated airspeed is the speed that gives,
at sea-level standard conditions, the impact pressure ``qc = p_t − p`` that the pitot tube sees:
isentropic (Saint-Venant) below Mach 1, the Rayleigh pitot formula (normal shock ahead of the probe)
above it. Each function has its inverse.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from functools import lru_cache
from typing import Final, NamedTuple

from simulator.codegen import compile_function, indented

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


def _layer_bases(delta_t_k: float) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """Base temperature (K) and pressure (Pa) of every layer of ISA+ΔT, integrated up from sea level."""
    temps = [T0_K + delta_t_k]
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


Layers = tuple[tuple[float, float, float, float, float], ...]
"""(base geopotential altitude m', base temperature K, base pressure Pa, lapse K/m', the power law's
exponent g0 M0 / (R* lapse), 0 for an isothermal layer) per layer."""


def _layers(delta_t_k: float) -> Layers:
    temps, pressures = _layer_bases(delta_t_k)
    exponents = tuple(_GMR / lapse if lapse != 0.0 else 0.0 for lapse in _LAPSE_K_PER_M)
    return tuple(zip(_BASES_H_M, temps, pressures, _LAPSE_K_PER_M, exponents, strict=True))


_LAYERS: Final = _layers(0.0)
_T_MIN_STANDARD_K: Final = _LAYERS[-1][1] + _LAYERS[-1][3] * (84_852.0 - _LAYERS[-1][0])
"""Lowest temperature of the standard atmosphere over its range (at its top, 84 852 m'), K."""


@lru_cache(maxsize=32)
def _offset_layers(delta_t_k: float) -> Layers:
    """Layers of ISA+ΔT (computed once per distinct offset)."""
    if not (math.isfinite(delta_t_k) and _T_MIN_STANDARD_K + delta_t_k > 0.0):
        raise ValueError(
            f"temperature offset delta_t_k = {delta_t_k!r} K is not finite or makes the temperature "
            f"non-positive (it must be above {-_T_MIN_STANDARD_K:.3f} K)"
        )
    return _layers(delta_t_k)


class Atmosphere(NamedTuple):
    """Static air properties at one altitude (SI)."""

    temperature_k: float
    pressure_pa: float
    density_kgm3: float
    speed_of_sound_mps: float


_new_tuple = tuple.__new__


def geopotential_altitude_m(h_m: float) -> float:
    """Geopotential altitude (m') of a geometric altitude ``h_m`` (m above MSL)."""
    return R0_M * h_m / (R0_M + h_m)


def _altitude_error(h_m: float) -> None:
    raise ValueError(
        f"altitude {h_m!r} m is outside the standard atmosphere's range "
        f"[{H_MIN_M:.0f} m, {H_MAX_M:.0f} m] (geometric)"
    )


ISA_SOURCE: Final = (
    "if not (H_MIN_M <= isa_h <= H_MAX_M):  # also catches NaN",
    "    _altitude_error(isa_h)",
    "isa_hp = R0_M * isa_h / (R0_M + isa_h)",
    "isa_layers = _LAYERS if isa_dt == 0.0 else _offset_layers(isa_dt)",
    "isa_layer = isa_layers[0]",
    "if isa_hp >= _TROPOPAUSE_M:  # above the first layer: the highest whose base is not above",
    "    for isa_candidate in isa_layers:",
    "        if isa_hp >= isa_candidate[0]:",
    "            isa_layer = isa_candidate",
    "        else:",
    "            break",
    "isa_hb, isa_tb, isa_pb, isa_lapse, isa_exponent = isa_layer",
    "if isa_lapse == 0.0:",
    "    isa_t = isa_tb",
    "    isa_p = isa_pb * math.exp(-_GMR * (isa_hp - isa_hb) / isa_tb)",
    "else:",
    "    isa_t = isa_tb + isa_lapse * (isa_hp - isa_hb)",
    "    isa_p = isa_pb * (isa_tb / isa_t) ** isa_exponent",
    "isa_rho = isa_p / (R_AIR * isa_t)",
    "isa_a = math.sqrt(GAMMA_R_AIR * isa_t)",
)
"""The standard atmosphere as source lines (see :func:`isa`): from the locals ``isa_h`` (geometric
altitude, m) and ``isa_dt`` (ΔT, K) the temperature ``isa_t`` (K), pressure ``isa_p`` (Pa), density
``isa_rho`` (kg/m³) and speed of sound ``isa_a`` (m/s), with :data:`ISA_NAMESPACE` bound. The one copy
behind :func:`isa` and the airframes' generated rates."""

ISA_NAMESPACE: Final = {
    "math": math,
    "H_MIN_M": H_MIN_M,
    "H_MAX_M": H_MAX_M,
    "R0_M": R0_M,
    "R_AIR": R_AIR,
    "GAMMA_R_AIR": GAMMA * R_AIR,
    "_GMR": _GMR,
    "_TROPOPAUSE_M": _BASES_H_M[1],
    "_LAYERS": _LAYERS,
    "_offset_layers": _offset_layers,
    "_altitude_error": _altitude_error,
}

isa: Callable[..., Atmosphere] = compile_function(
    "isa",
    [
        "def isa(h_m, delta_t_k=0.0):",
        "    isa_h, isa_dt = h_m, delta_t_k",
        *indented(ISA_SOURCE),
        # Atmosphere(...) without the named tuple's Python-level __new__ (the airframe calls this per rate)
        "    return _new_tuple(Atmosphere, (isa_t, isa_p, isa_rho, isa_a))",
    ],
    {**ISA_NAMESPACE, "_new_tuple": _new_tuple, "Atmosphere": Atmosphere},
)
isa.__doc__ = """isa(h_m, delta_t_k=0.0) -> Atmosphere

U.S. Standard Atmosphere 1976 at geometric altitude ``h_m`` (m above mean sea level).

``delta_t_k`` is the non-standard day's temperature offset, K (ISA+ΔT: see the module docstring for
the pressure convention). Valid from -5 km to 86 km geometric; below sea level the first layer is
extrapolated (as ISA does). Raises ValueError for NaN or an altitude outside that range, and for an
offset that is not finite or makes the temperature non-positive (:data:`ISA_SOURCE`).
"""


# --------------------------------------------------------------------------------------------------
# Airspeeds
# --------------------------------------------------------------------------------------------------

A0_MPS: Final = math.sqrt(GAMMA * R_AIR * T0_K)
"""Sea-level standard speed of sound, m/s (≈ 340.294)."""
_RAYLEIGH_K: Final = 7.2**3.5 / 6.0
"""Rayleigh pitot constant for γ = 1.4: p_t2/p = K M⁷ / (7 M² − 1)^2.5 (K ≈ 166.9216)."""


_SONIC_PITOT_RATIO: Final = (1.0 + 0.5 * (GAMMA - 1.0)) ** (GAMMA / (GAMMA - 1.0))
"""p_t/p at Mach 1 (≈ 1.8929): the isentropic and Rayleigh formulas meet here."""


def _check_speed(name: str, value: float) -> None:
    if not (value >= 0.0 and math.isfinite(value)):
        raise ValueError(f"{name} must be a finite, non-negative number, got {value!r}")


def impact_pressure_pa(mach: float, pressure_pa: float) -> float:
    """Impact pressure ``qc = p_t − p`` (Pa) of a pitot tube at Mach ``mach`` in static pressure
    ``pressure_pa``: isentropic below Mach 1, Rayleigh pitot formula (normal shock) from Mach 1 up."""
    _check_speed("mach", mach)
    m2 = mach * mach
    g = GAMMA
    if mach < 1.0:  # (1 + 0.2 M²)^3.5 − 1, without the cancellation at low speed
        return pressure_pa * math.expm1(g / (g - 1.0) * math.log1p(0.5 * (g - 1.0) * m2))
    shock = ((g + 1.0) ** 2 * m2 / (4.0 * g * m2 - 2.0 * (g - 1.0))) ** (g / (g - 1.0))
    return pressure_pa * (shock * (1.0 - g + 2.0 * g * m2) / (g + 1.0) - 1.0)


def mach_from_impact_pressure(qc_pa: float, pressure_pa: float) -> float:
    """Mach number whose pitot impact pressure in static pressure ``pressure_pa`` is ``qc_pa`` (Pa).

    The inverse of :func:`impact_pressure_pa`: closed form below Mach 1; above it, the fixed-point
    iteration ``M = 0.881284 √((qc/p + 1)(1 − 1/(7M²))^2.5)`` of the Rayleigh formula, to 1e-13.
    """
    _check_speed("impact pressure qc_pa", qc_pa)
    excess = qc_pa / pressure_pa
    if excess < _SONIC_PITOT_RATIO - 1.0:
        return math.sqrt(2.0 / (GAMMA - 1.0) * math.expm1((GAMMA - 1.0) / GAMMA * math.log1p(excess)))
    ratio = excess + 1.0
    k = math.sqrt(7.0**2.5 / _RAYLEIGH_K)  # 0.881284
    mach = 1.0
    for _ in range(100):
        previous = mach
        mach = k * math.sqrt(ratio * (1.0 - 1.0 / (7.0 * mach * mach)) ** 2.5)
        if abs(mach - previous) < 1e-13:
            break
    return mach


def equivalent_airspeed_mps(tas_mps: float, density_kgm3: float) -> float:
    """Equivalent airspeed ``TAS √(ρ/ρ0)``, m/s, of true airspeed ``tas_mps`` in air of that density."""
    _check_speed("true airspeed tas_mps", tas_mps)
    return tas_mps * math.sqrt(density_kgm3 / RHO0_KGPM3)


def true_airspeed_from_equivalent_mps(eas_mps: float, density_kgm3: float) -> float:
    """True airspeed, m/s, of equivalent airspeed ``eas_mps`` in air of density ``density_kgm3``."""
    _check_speed("equivalent airspeed eas_mps", eas_mps)
    return eas_mps * math.sqrt(RHO0_KGPM3 / density_kgm3)


def calibrated_airspeed_mps(tas_mps: float, atm: Atmosphere) -> float:
    """Calibrated airspeed, m/s, of true airspeed ``tas_mps`` in the static air ``atm``.

    The impact pressure at the flight Mach number, re-read as a speed at sea-level standard
    conditions (p0, a0): subsonic and supersonic (Rayleigh) branches on both sides.
    """
    _check_speed("true airspeed tas_mps", tas_mps)
    qc = impact_pressure_pa(tas_mps / atm.speed_of_sound_mps, atm.pressure_pa)
    return A0_MPS * mach_from_impact_pressure(qc, P0_PA)


def true_airspeed_from_calibrated_mps(cas_mps: float, atm: Atmosphere) -> float:
    """True airspeed, m/s, of calibrated airspeed ``cas_mps`` in the static air ``atm``."""
    _check_speed("calibrated airspeed cas_mps", cas_mps)
    qc = impact_pressure_pa(cas_mps / A0_MPS, P0_PA)
    return atm.speed_of_sound_mps * mach_from_impact_pressure(qc, atm.pressure_pa)
