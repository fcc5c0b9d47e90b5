"""Modes: the Navion against Nelson, naming and figures on known systems, approximations, the F-16."""

from __future__ import annotations

import math

import numpy as np
import pytest

from simulator.aircraft import load_aircraft
from simulator.atmosphere import isa
from simulator.linearise import LinearModel, linearise
from simulator.modes import approximations, mode, modes
from simulator.trim import FlightCondition, trim, trim_straight_level

NAVION = load_aircraft("navion")
U0_MPS = 176 * 0.3048  # Nelson's reference condition: sea level, 176 ft/s
SEA_LEVEL_M = 10.0  # Nelson's "sea level", with the wheels clear of the runway (h = 0): ρ 0.1 % below ρ0


@pytest.fixture(scope="module")
def navion() -> LinearModel:
    return linearise(NAVION, trim_straight_level(NAVION, SEA_LEVEL_M, U0_MPS), "stability")


def test_navion_longitudinal_modes_against_nelson(navion: LinearModel) -> None:
    """Nelson: short period −2.49 ± 2.60j (ωn 3.60, ζ 0.69); phugoid −0.017 ± 0.213j (ωn 0.214, ζ 0.080).

    Tolerance 5 % (the issue's) on frequency and damping. The phugoid damping holds it because the
    Navion's thrust does not change with speed, as Nelson's Xu = −2 CD0 q̄S/(m u0) = −0.045 1/s assumes
    (navion.toml); a constant-power propeller would add −T0/(m u0) ≈ −0.021 1/s and give ζ 0.128.
    """
    lon = navion.longitudinal()
    sp, ph = mode(modes(lon), "short period"), mode(modes(lon), "phugoid")
    assert sp.natural_frequency_radps == pytest.approx(3.60, rel=0.05)
    assert sp.damping_ratio == pytest.approx(0.69, rel=0.05)
    assert ph.natural_frequency_radps == pytest.approx(0.214, rel=0.05)
    assert ph.damping_ratio == pytest.approx(0.080, rel=0.05)


def _nelson_spiral_from_cn_beta() -> float:
    """The spiral root of Nelson's dimensional lateral matrix (imperial units, his App. B figures) with
    Nβ recomputed from his Cnβ = 0.071 (sea level, ρ 0.0023769 slug/ft³, u0 176 ft/s), 1/s."""
    u0, g = 176.0, 32.174
    n_beta = 0.5 * 0.0023769 * u0**2 * 184.0 * 33.4 / 3530.0 * 0.071
    a = np.array([
        [-45.72 / u0, 0.0, -1.0, g / u0],
        [-15.982, -8.402, 2.193, 0.0],
        [n_beta, -0.3498, -0.7605, 0.0],
        [0.0, 1.0, 0.0, 0.0],
    ])  # fmt: skip
    return min(np.linalg.eigvals(a).real, key=abs)


def test_navion_lateral_modes_against_nelson(navion: LinearModel) -> None:
    """Nelson: roll −8.43; Dutch roll −0.49 ± 2.34j (ωn 2.39, ζ 0.21); spiral −0.0088 (1/s).

    5 % on the roll and the Dutch roll. The spiral root is the small difference of two products
    (Lβ Nr − Lr Nβ, 2.2 out of 12 1/s³), so it shows Nelson's rounding: his Nβ = 4.495 1/s² is not his
    Cnβ q̄Sb/Iz = 0.071 · 226 238 / 3530 = 4.550; his own dimensional lateral matrix gives −0.00874
    with 4.495 (his printed −0.0088) and −0.00820 with 4.550. Ours must match the latter, re-derived
    from his nondimensional data, within 3 % (the α and drag terms our model adds), and the printed
    value within 10 %.
    """
    lat = modes(navion.lateral())
    assert mode(lat, "roll subsidence").eigenvalue.real == pytest.approx(-8.43, rel=0.05)
    dutch = mode(lat, "Dutch roll")
    assert dutch.natural_frequency_radps == pytest.approx(2.39, rel=0.05)
    assert dutch.damping_ratio == pytest.approx(0.21, rel=0.05)
    spiral = mode(lat, "spiral")
    assert spiral.eigenvalue.real == pytest.approx(_nelson_spiral_from_cn_beta(), rel=0.03)
    assert spiral.eigenvalue.real == pytest.approx(-0.0088, rel=0.10)
    assert spiral.time_to_half_s == pytest.approx(math.log(2) / 0.0088, rel=0.10)


def test_full_model_names_every_mode_and_matches_the_decoupled_sets(navion: LinearModel) -> None:
    full = modes(navion)
    names = [m.name for m in full]
    assert names == [
        "short period",
        "phugoid",
        "roll subsidence",
        "Dutch roll",
        "spiral",
        "height",
        "heading",
    ]
    for decoupled in (modes(navion.longitudinal()), modes(navion.lateral())):
        for m in decoupled:  # the phugoid couples with the height mode in the full set: 1 %
            assert mode(full, m.name).eigenvalue == pytest.approx(m.eigenvalue, rel=0.01)
    assert mode(full, "heading").natural_frequency_radps < 1e-9


def test_a_coupled_model_names_its_modes_as_its_decoupled_sets_do() -> None:
    """The C172's propeller torque changes with the air's density, so its height mode turns the aircraft
    a little; over that mode's 20-minute time constant the heading dominates its eigenvector (in the
    comparable units, r/|λ| and ψ), which named it "spiral" and the spiral a second "roll subsidence".
    Named by the decoupled sets' eigenvectors, each keeps its name (measured at 1000 m, 50 m/s: spiral
    −0.0183 1/s, the lateral set's −0.0191, the propeller's gyroscopic moment coupling its pitch and yaw
    rates; height −0.00079 1/s)."""
    c172 = load_aircraft("c172")
    full = linearise(c172, trim_straight_level(c172, 1000.0, 50.0), "stability")
    coupled = np.abs(full.a[np.ix_([full.states.index("r_s")], [full.states.index("h")])]).item()
    assert coupled > 0.0  # the torque's density lapse couples yaw to height
    names = [m.name for m in modes(full)]
    assert sorted(names) == sorted(
        ["short period", "phugoid", "roll subsidence", "Dutch roll", "spiral", "height", "heading"]
    )
    assert mode(modes(full), "spiral").eigenvalue.real == pytest.approx(
        mode(modes(full.lateral()), "spiral").eigenvalue.real, rel=0.06
    )
    assert abs(mode(modes(full), "height").eigenvalue) < 0.1 * abs(mode(modes(full), "spiral").eigenvalue)


def test_mode_figures_and_shapes_on_a_known_system() -> None:
    """A = diag-blocks with λ = −0.5 ± 2j (lon: α, q) and +0.1 (lat: φ, unstable): the figures by hand."""
    a = np.zeros((3, 3))
    a[0, 0], a[0, 1], a[1, 0], a[1, 1] = -0.5, 1.0, -4.0, -0.5  # α̇ = −0.5α + q, q̇ = −4α − 0.5q
    a[2, 2] = 0.1
    lin = LinearModel(a, np.zeros((3, 1)), np.eye(3), np.zeros((3, 1)), ("alpha", "q", "phi"),
                      ("rad", "rad/s", "rad"), ("elevator",), ("rad",), ("V", "alpha", "q"),
                      ("m/s", "rad", "rad/s"), np.zeros(3), np.zeros(1), np.array([50.0, 0.0, 0.0]),
                      "stability", ("lon", "lon", "lat"))  # fmt: skip
    found = modes(lin)
    osc = next(m for m in found if m.oscillatory)
    assert osc.eigenvalue == pytest.approx(complex(-0.5, 2.0))
    assert osc.natural_frequency_radps == pytest.approx(math.hypot(0.5, 2.0))
    assert osc.damping_ratio == pytest.approx(0.5 / math.hypot(0.5, 2.0))
    assert osc.period_s == pytest.approx(math.pi)
    assert osc.time_to_half_s == pytest.approx(math.log(2) / 0.5) and osc.time_to_double_s is None
    # shape: α : q/|λ| with q = (λ + 0.5) α = 2j α; normalised so the largest is 1 at phase 0
    assert abs(osc.shape["alpha"]) == pytest.approx(1.0)
    assert abs(osc.shape["q"]) == pytest.approx(2.0 / math.hypot(0.5, 2.0))
    assert abs(osc.shape["phi"]) < 1e-12
    unstable = next(m for m in found if not m.oscillatory)
    assert unstable.time_to_double_s == pytest.approx(math.log(2) / 0.1) and unstable.time_to_half_s is None
    assert unstable.damping_ratio == pytest.approx(-1.0)
    with pytest.raises(ValueError, match="no 'spiral' mode"):
        mode(found, "spiral")


def test_approximations_beside_the_exact_modes(navion: LinearModel) -> None:
    """Navion: short period (α, q block) within 1 % of exact, roll (Lp) 1 %, spiral 15 % (measured 11 %),
    Dutch roll (β, r block) ωn 10 % (measured 9 %, the roll coupling it leaves out), phugoid Lanchester
    ωn = √2 g/u0 within 25 % (it ignores the thrust and the α change, measured 21 %)."""
    exact = {m.name: m for m in modes(navion)}
    approx = approximations(navion)
    assert approx["short period"].eigenvalue == pytest.approx(exact["short period"].eigenvalue, rel=0.01)
    assert approx["roll subsidence"].eigenvalue == pytest.approx(
        exact["roll subsidence"].eigenvalue, rel=0.01
    )
    assert approx["spiral"].eigenvalue.real == pytest.approx(exact["spiral"].eigenvalue.real, rel=0.15)
    dutch = approx["Dutch roll"].natural_frequency_radps
    assert dutch == pytest.approx(exact["Dutch roll"].natural_frequency_radps, rel=0.10)
    lanchester = math.sqrt(2.0) * 9.80665 / U0_MPS
    assert approx["phugoid"].natural_frequency_radps == pytest.approx(lanchester, rel=0.01)
    phugoid = exact["phugoid"].natural_frequency_radps
    assert approx["phugoid"].natural_frequency_radps == pytest.approx(phugoid, rel=0.25)
    with pytest.raises(ValueError, match="stability-axis"):
        approximations(linearise(NAVION, trim_straight_level(NAVION, SEA_LEVEL_M, U0_MPS), "body"))


def test_f16_modes_at_its_verification_condition() -> None:
    """10,013 ft, Mach 0.52, CG 25 % MAC. Measured (full model): short period −1.122 ± 2.214j (ωn 2.48,
    ζ 0.45), phugoid ωn 0.081 ζ 0.077, roll −2.93, Dutch roll ωn 3.30 ζ 0.117, spiral −0.010 (stable),
    actuators at −1/τ = −20.2 1/s and the engine lag at −1 1/s (Stevens & Lewis' power-state time
    constant at low power). No published modes at this condition are in REFERENCES.md, so the checks
    are what must hold: every mode is there and named, the own-state modes are exactly the data."""
    h = 10_013 * 0.3048
    f16 = load_aircraft("f16")
    result = trim(f16, FlightCondition(h, 0.52 * isa(h).speed_of_sound_mps))
    full = modes(linearise(f16, result, "stability"))
    names = [m.name for m in full]
    for name in (
        "short period",
        "phugoid",
        "height",
        "roll subsidence",
        "Dutch roll",
        "spiral",
        "heading",
        "elevator_position lag",
        "aileron_position lag",
        "rudder_position lag",
        "engine_power lag",
    ):
        assert name in names  # fmt: skip
    for surface in ("elevator", "aileron", "rudder"):
        assert mode(full, f"{surface}_position lag").eigenvalue == pytest.approx(-20.2, rel=1e-6)
    sp = mode(full, "short period")
    assert sp.natural_frequency_radps == pytest.approx(2.48, rel=0.01)
    assert sp.damping_ratio == pytest.approx(0.452, rel=0.01)
    assert mode(full, "Dutch roll").damping_ratio == pytest.approx(0.117, rel=0.01)
    assert all(m.eigenvalue.real < 1e-9 for m in full)  # stable at 25 % MAC
