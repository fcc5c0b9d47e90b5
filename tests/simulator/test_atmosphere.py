"""US Standard Atmosphere 1976 against its published table at the layer boundaries.

Table values (U.S. Standard Atmosphere 1976, Table I, at geopotential altitudes) are printed to five
significant figures (temperature to 0.01 K). Tolerance: one unit in the last printed digit (e.g.
±1 Pa at 22632 Pa, ±0.00001 kg/m³ at 0.36391 kg/m³). Half a unit would be the rounding alone; the
other half allows for the table having been computed with slightly different arithmetic: our
closed-form value at 11 km is 0.363918 kg/m³, which rounds to 0.36392, not to the quoted 0.36391
(all other entries round to the printed figure). The model is the closed-form hydrostatic solution,
so any error beyond that is a bug.
"""

from __future__ import annotations

import itertools
import math

import pytest

from simulator.atmosphere import R0_M, geopotential_altitude_m, isa

# geopotential km: (T K, p Pa, rho kg/m³)
TABLE = {
    0.0: ("288.15", "101325", "1.2250"),
    11.0: ("216.65", "22632", "0.36391"),
    20.0: ("216.65", "5474.9", "0.088035"),
    32.0: ("228.65", "868.02", "0.013225"),
    47.0: ("270.65", "110.91", "0.0014275"),
    51.0: ("270.65", "66.939", "0.00086160"),
    71.0: ("214.65", "3.9564", "0.000064211"),
}


def printed_unit(text: str) -> float:
    """One unit in the last printed digit of a table entry."""
    decimals = len(text.split(".")[1]) if "." in text else 0
    return 10.0**-decimals


def geometric_m(h_geopotential_m: float) -> float:
    return R0_M * h_geopotential_m / (R0_M - h_geopotential_m)


@pytest.mark.parametrize("h_km", sorted(TABLE))
def test_layer_boundaries_match_table(h_km: float) -> None:
    t, p, rho = (float(v) for v in TABLE[h_km])
    t_unit, p_unit, rho_unit = (printed_unit(v) for v in TABLE[h_km])
    atm = isa(geometric_m(h_km * 1000.0))
    assert atm.temperature_k == pytest.approx(t, abs=0.5 * t_unit)
    assert atm.pressure_pa == pytest.approx(p, abs=p_unit)
    assert atm.density_kgm3 == pytest.approx(rho, abs=rho_unit)
    assert atm.speed_of_sound_mps == pytest.approx(math.sqrt(1.4 * 287.0531 * t), rel=1e-5)


def test_sea_level_speed_of_sound() -> None:
    assert isa(0.0).speed_of_sound_mps == pytest.approx(340.294, abs=0.001)


def test_geopotential_conversion() -> None:
    assert geopotential_altitude_m(0.0) == 0.0
    assert geopotential_altitude_m(11_019.0) == pytest.approx(11_000.0, abs=0.1)
    assert geopotential_altitude_m(86_000.0) == pytest.approx(84_852.0, abs=0.5)


def test_continuous_across_boundaries() -> None:
    for h_km in (11.0, 20.0, 32.0, 47.0, 51.0, 71.0):
        h = geometric_m(h_km * 1000.0)
        below, above = isa(h - 1e-6), isa(h + 1e-6)
        assert above.temperature_k == pytest.approx(below.temperature_k, abs=1e-6)
        assert above.pressure_pa == pytest.approx(below.pressure_pa, rel=1e-9)


def test_range_ends() -> None:
    top = isa(86_000.0)
    assert top.temperature_k == pytest.approx(186.946, abs=0.01)  # molecular-scale temperature
    assert top.pressure_pa == pytest.approx(0.37338, rel=2e-4)
    low = isa(-5_000.0)
    assert low.temperature_k == pytest.approx(320.676, abs=0.01)
    assert low.pressure_pa == pytest.approx(177_680.0, rel=1e-3)


def test_monotonic_pressure() -> None:
    values = [isa(h).pressure_pa for h in range(-5000, 86001, 500)]
    assert all(b < a for a, b in itertools.pairwise(values))


@pytest.mark.parametrize("h", [-5000.1, 86000.1, 1e6, -1e6, float("nan"), float("inf"), float("-inf")])
def test_out_of_range_raises(h: float) -> None:
    with pytest.raises(ValueError, match=r"outside the standard atmosphere's range"):
        isa(h)
