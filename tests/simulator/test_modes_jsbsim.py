"""Our C172 modes against JSBSim's FGLinearization of its c172p, the aircraft whose data ours is built
from (simulator/data/aircraft/c172.toml). The F-16s are different data (ours: NASA's DAVE-ML; JSBSim's
f16: its own tables), so they are not compared."""

from __future__ import annotations

import dataclasses

import jsbsim
import numpy as np
import pytest

from simulator.aircraft import load_aircraft
from simulator.linearise import linearise
from simulator.modes import mode, modes
from simulator.trim import trim_straight_level

SLUGFT2_KGM2 = 1.35581795
H_M, V_MPS = 1000.0, 50.0


def jsbsim_c172p_at(h_m: float, v_mps: float):
    """JSBSim's c172p trimmed (``do_simple_trim``) at h, TAS and its FGLinearization about that trim."""
    fdm = jsbsim.FGFDMExec(None)
    fdm.set_debug_level(0)
    assert fdm.load_model("c172p")
    fdm["ic/h-sl-ft"] = h_m / 0.3048
    fdm["ic/vt-fps"] = v_mps / 0.3048
    fdm["ic/gamma-deg"] = 0.0
    fdm["ic/psi-true-deg"] = 0.0
    fdm.run_ic()
    fdm["propulsion/set-running"] = -1
    fdm["fcs/mixture-cmd-norm"] = 1.0
    fdm["simulation/do_simple_trim"] = 1
    return fdm, jsbsim.FGLinearization(fdm)


def _pairs(values: np.ndarray) -> list[complex]:
    return sorted((complex(v) for v in values if v.imag > 1e-6), key=abs)


def test_c172_modes_against_jsbsim_fglinearization() -> None:
    """1000 m, 50 m/s. JSBSim's c172p counts the point masses' inertia (fuel tanks at ±112 in in the
    wings, the pilot): its Ixx is 1524 slug·ft², not its file's bare 948 (Izz 2526 vs 1967, Iyy 1384 vs
    1346). Our c172.toml carries that loaded inertia (checked here to 0.1 %); with the bare figures our
    roll subsidence was −10.1 1/s against JSBSim's −6.39; with the loaded ones it is −6.30. Its
    products of inertia too (∫xz dm 22.6 kg·m²; without them the Dutch roll's ζ was 0.194).

    Then, measured (ours vs JSBSim): short period ωn 6.56 vs 6.51, ζ 0.612 vs 0.615; Dutch roll ωn 2.278
    vs 2.279, ζ 0.191 vs 0.191; roll −6.39 vs −6.39; phugoid ωn 0.259 vs 0.257, ζ 0.096 vs 0.103;
    spiral −0.0191 vs −0.0192 (before the moments were about JSBSim's reference point with the elevator
    and rudder in the slipstream: short period 6.34, ζ 0.633, Dutch roll 2.247, ζ 0.199, phugoid ζ 0.093;
    before CYp and CYr: Dutch roll 2.296, ζ 0.192, roll −6.32, spiral −0.0207; with CYp, CYr and Clr
    constants at the cruise α 0.0225 rad instead of JSBSim's tables in α, at a trim α here of 0.0227
    rad: spiral −0.0174; without the elevator's and the sideslip's drag, CDδe and CDβ: phugoid ζ 0.088).
    Tolerances, and why they differ: 2 % on the short period, the roll and the Dutch-roll frequency, 5 %
    on the Dutch-roll damping (ours linearises JSBSim's lift and drag tables and leaves out CLα̇; the
    trim α differs by 0.02°); on the phugoid 5 % in frequency and 10 % in damping (the speed
    derivatives: our constant-torque engine and instantaneous propeller against JSBSim's piston model
    with an rpm state, and with them the slipstream's share of the elevator's trim moment); the spiral
    within 5 % (the small difference Lβ Nr − Lr Nβ; the constants were 9 % off it)."""
    fdm, lin = jsbsim_c172p_at(H_M, V_MPS)
    names = list(lin.x_names)
    a = np.array(lin.system_matrix)
    lon = [names.index(n) for n in ("Vt", "Alpha", "Theta", "Q", "Rpm0")]
    lat = [names.index(n) for n in ("Beta", "Phi", "P", "R")]
    j_phugoid, j_short = _pairs(np.linalg.eigvals(a[np.ix_(lon, lon)]))
    lat_values = np.linalg.eigvals(a[np.ix_(lat, lat)])
    (j_dutch,) = _pairs(lat_values)
    j_roll, j_spiral = sorted((v.real for v in lat_values if abs(v.imag) < 1e-9), key=abs)[::-1]

    # Our file carries JSBSim's loaded inertia (its point masses included): the same data. JSBSim's
    # products are the inertia matrix's terms, −∫ dm in its structural frame (x aft, z up); ours are
    # ∫ dm in body axes (x forward, z down): ∫xz the same, ∫xy and ∫yz turned.
    for axis, sign in (("ixx", 1), ("iyy", 1), ("izz", 1), ("ixy", 1), ("ixz", -1), ("iyz", 1)):
        theirs = sign * fdm[f"inertia/{axis}-slugs_ft2"] * SLUGFT2_KGM2
        assert getattr(load_aircraft("c172"), f"{axis}_kgm2") == pytest.approx(theirs, rel=1e-3), axis
    # JSBSim's c172p adds its propeller's gyroscopic moment with the sign turned (+ω × H; ours −ω × H,
    # tests/simulator/test_propulsion.py): compared without it (with ours the spiral is −0.0183)
    loaded = load_aircraft("c172")
    c172 = dataclasses.replace(
        loaded, propeller=dataclasses.replace(loaded.propeller, polar_inertia_kgm2=0.0)
    )
    ours = modes(linearise(c172, trim_straight_level(c172, H_M, V_MPS), "stability"))

    def close(name: str, theirs: complex, rel_wn: float, rel_zeta: float) -> None:
        m = mode(ours, name)
        assert m.natural_frequency_radps == pytest.approx(abs(theirs), rel=rel_wn), name
        assert m.damping_ratio == pytest.approx(-theirs.real / abs(theirs), rel=rel_zeta), name

    close("short period", j_short, 0.02, 0.02)
    close("Dutch roll", j_dutch, 0.02, 0.05)
    close("phugoid", j_phugoid, 0.05, 0.10)
    assert mode(ours, "roll subsidence").eigenvalue.real == pytest.approx(j_roll, rel=0.02)
    spiral = mode(ours, "spiral").eigenvalue.real
    assert spiral < 0.0 and j_spiral < 0.0
    assert spiral == pytest.approx(j_spiral, rel=0.05)
