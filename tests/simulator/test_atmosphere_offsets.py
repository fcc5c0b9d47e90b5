"""ISA+ΔT and airspeeds (EAS, CAS, impact pressure) against JSBSim 1.3 and published figures.

JSBSim's standard atmosphere is an independent implementation of US 1976 (FGStandardAtmosphere) that
uses the same non-standard-day convention (a uniform ΔT, sea-level pressure held, hydrostatic
pressure of the offset column). Its table ends at 84.852 km geopotential (86 km geometric); above
that JSBSim holds the temperature constant (186.946 K at 91 km, measured), where ours refuses.

Tolerances, from the differences measured at 23 altitudes × 3 offsets (worst case in brackets):
* temperature 1e-6 relative [5.3e-7 at 86 km; < 5e-10 below]: both evaluate the same linear profile.
* pressure and density 5e-5 relative [4.1e-5 at 86 km]: JSBSim's sea-level pressure is
  2116.228 psf = 101325.54 Pa (5.4e-6 high), and its molar mass of air (28.9645 g/mol against the
  standard's 28.9644) changes the hydrostatic exponent by 3.5e-6, which accumulates over the ≈ 12.5
  e-foldings of pressure up to 86 km to ≈ 4.3e-5. A wrong lapse rate, layer base or ΔT convention
  gives errors of order 1e-3 or more.
"""

from __future__ import annotations

import math

import jsbsim
import pytest
from hypothesis import given
from hypothesis import strategies as st

from simulator.atmosphere import (
    A0_MPS,
    P0_PA,
    RHO0_KGPM3,
    calibrated_airspeed_mps,
    equivalent_airspeed_mps,
    impact_pressure_pa,
    isa,
    mach_from_impact_pressure,
    true_airspeed_from_calibrated_mps,
    true_airspeed_from_equivalent_mps,
)

FT_M = 0.3048
PSF_PA = 4.4482216152605 / FT_M**2
SLUGFT3_KGM3 = 14.593902937206 / FT_M**3
KT_MPS = 1852.0 / 3600.0
ALTITUDES_M = [0, 500, 1000, 2000, 3000, 5000, 8000, 11000, 11019, 15000, 20000, 25000, 32000]
ALTITUDES_M += [40000, 47000, 50000, 51000, 60000, 71000, 75000, 80000, 84000, 86000]


@pytest.fixture(scope="module")
def fdm():
    exec_ = jsbsim.FGFDMExec(None)
    exec_.set_debug_level(0)
    exec_.load_model("c172p")  # any model: the atmosphere is the executive's, the aircraft only hosts the IC
    return exec_


def jsbsim_air(fdm, h_m: float, delta_t_k: float) -> tuple[float, float, float]:
    fdm["atmosphere/delta-T"] = delta_t_k * 1.8
    fdm["ic/h-sl-ft"] = h_m / FT_M
    fdm.run_ic()
    return (
        fdm["atmosphere/T-R"] / 1.8,
        fdm["atmosphere/P-psf"] * PSF_PA,
        fdm["atmosphere/rho-slugs_ft3"] * SLUGFT3_KGM3,
    )


@pytest.mark.parametrize("delta_t_k", [0.0, 20.0, -15.0])
def test_matches_jsbsim_standard_atmosphere(fdm, delta_t_k: float) -> None:
    for h in ALTITUDES_M:
        t, p, rho = jsbsim_air(fdm, h, delta_t_k)
        ours = isa(float(h), delta_t_k)
        assert ours.temperature_k == pytest.approx(t, rel=1e-6), h
        assert ours.pressure_pa == pytest.approx(p, rel=5e-5), h
        assert ours.density_kgm3 == pytest.approx(rho, rel=5e-5), h


def test_offset_shifts_temperature_and_keeps_sea_level_pressure() -> None:
    """ISA+20: T is 20 K higher at every altitude; at sea level p is p0 and ρ falls as 1/T; aloft the
    warmer column is thicker, so p is higher than standard at the same altitude."""
    assert isa(0.0, 20.0).pressure_pa == P0_PA
    assert isa(0.0, 20.0).density_kgm3 == pytest.approx(isa(0.0).density_kgm3 * 288.15 / 308.15, rel=1e-14)
    for h in (0.0, 3000.0, 11_000.0, 30_000.0, 80_000.0):
        hot, std = isa(h, 20.0), isa(h)
        assert hot.temperature_k - std.temperature_k == pytest.approx(20.0, abs=1e-9)
        assert hot.speed_of_sound_mps == pytest.approx(
            math.sqrt(1.4 * 287.0531 * hot.temperature_k), rel=1e-5
        )
        if h > 0.0:
            assert hot.pressure_pa > std.pressure_pa
            assert isa(h, -20.0).pressure_pa < std.pressure_pa
    assert isa(5000.0, 0.0) == isa(5000.0)


@pytest.mark.parametrize("delta_t_k", [float("nan"), float("inf"), -187.0, -300.0])
def test_bad_offset_raises(delta_t_k: float) -> None:
    with pytest.raises(ValueError, match="temperature offset delta_t_k"):
        isa(1000.0, delta_t_k)


def test_pitot_ratios_match_naca_1135() -> None:
    """NACA Report 1135 (Ames Research Staff, 1953), γ = 1.4: isentropic p/p_t at M = 1 is 0.52828
    (so p_t/p = 1.89293); Rayleigh pitot p_t2/p1 at M = 2 is 5.6404. Tolerance: the table's last digit."""
    assert impact_pressure_pa(1.0, 1.0) + 1.0 == pytest.approx(1.0 / 0.52828, abs=5e-5)
    assert impact_pressure_pa(2.0, 1.0) + 1.0 == pytest.approx(5.6404, abs=1e-4)
    # The two branches meet at Mach 1 (continuity of the pitot formula).
    assert impact_pressure_pa(1.0 - 1e-12, 1.0) == pytest.approx(impact_pressure_pa(1.0, 1.0), rel=1e-10)


@given(st.floats(0.0, 5.0), st.floats(1.0, 2e5))
def test_mach_from_impact_pressure_inverts(mach: float, p: float) -> None:
    assert mach_from_impact_pressure(impact_pressure_pa(mach, p), p) == pytest.approx(mach, abs=1e-9)


def test_sea_level_standard_speeds_are_equal() -> None:
    sea = isa(0.0)
    for tas in (0.0, 30.0, 120.0, 250.0, A0_MPS, 500.0):
        assert calibrated_airspeed_mps(tas, sea) == pytest.approx(tas, rel=1e-12, abs=1e-12)
        assert equivalent_airspeed_mps(tas, sea.density_kgm3) == pytest.approx(tas, rel=1e-12)


@pytest.mark.parametrize(
    ("h_m", "tas_mps", "delta_t_k"),
    [(3048.0, 150.0, 0.0), (6000.0, 200.0, 15.0), (11_000.0, 250.0, -10.0), (12_192.0, 590.0, 0.0)],
)
def test_cas_and_eas_match_jsbsim(fdm, h_m: float, tas_mps: float, delta_t_k: float) -> None:
    """JSBSim's FGAuxiliary computes Vc from the impact pressure (with the Rayleigh formula above
    Mach 1: the last case is Mach 2) and Ve from the density ratio. Tolerance 1e-5 relative: the
    atmosphere's 5e-5 enters CAS as a square root and as a ratio of nearly equal pressures."""
    fdm["atmosphere/delta-T"] = delta_t_k * 1.8
    fdm["ic/h-sl-ft"] = h_m / FT_M
    fdm["ic/vt-fps"] = tas_mps / FT_M
    fdm["ic/alpha-deg"] = 0.0
    fdm["ic/beta-deg"] = 0.0
    fdm.run_ic()
    atm = isa(h_m, delta_t_k)
    assert calibrated_airspeed_mps(tas_mps, atm) == pytest.approx(fdm["velocities/vc-kts"] * KT_MPS, rel=1e-5)
    assert equivalent_airspeed_mps(tas_mps, atm.density_kgm3) == pytest.approx(
        fdm["velocities/ve-kts"] * KT_MPS, rel=1e-5
    )


@given(st.floats(-5000.0, 86_000.0), st.floats(0.0, 1000.0), st.floats(-40.0, 40.0))
def test_airspeed_inverses_round_trip(h_m: float, tas_mps: float, delta_t_k: float) -> None:
    atm = isa(h_m, delta_t_k)
    cas = calibrated_airspeed_mps(tas_mps, atm)
    assert true_airspeed_from_calibrated_mps(cas, atm) == pytest.approx(tas_mps, rel=1e-9, abs=1e-9)
    eas = equivalent_airspeed_mps(tas_mps, atm.density_kgm3)
    assert true_airspeed_from_equivalent_mps(eas, atm.density_kgm3) == pytest.approx(tas_mps, rel=1e-12)
    if atm.density_kgm3 < 0.99 * RHO0_KGPM3 and tas_mps > 1.0:  # thinner air: indicated speeds read low
        assert eas < tas_mps
        assert cas < tas_mps


@pytest.mark.parametrize("bad", [-1.0, float("nan"), float("inf")])
def test_bad_speed_raises(bad: float) -> None:
    with pytest.raises(ValueError, match="true airspeed tas_mps"):
        calibrated_airspeed_mps(bad, isa(0.0))
    with pytest.raises(ValueError, match="calibrated airspeed cas_mps"):
        true_airspeed_from_calibrated_mps(bad, isa(0.0))
