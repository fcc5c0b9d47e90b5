"""Our C172 modes against JSBSim's FGLinearization of its c172p, the aircraft whose data ours is built
from (simulator/data/aircraft/c172.toml). The F-16s are different data (ours: NASA's DAVE-ML; JSBSim's
f16: its own tables), so they are not compared."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import jsbsim
import numpy as np
import pytest
import zenoh
from scipy.optimize import curve_fit

from simulator import messages
from simulator.aircraft import load_aircraft
from simulator.linearise import linearise
from simulator.modes import mode, modes
from simulator.sim_node import SimConfig
from simulator.trim import trim_straight_level
from tests.helpers import fly_and_collect

SLUGFT2_KGM2 = 1.35581795
H_M, V_MPS = 1000.0, 50.0


def jsbsim_c172p_trimmed(h_m: float, v_mps: float) -> jsbsim.FGFDMExec:
    """JSBSim's c172p trimmed level (``do_simple_trim``) at h, TAS, engine running."""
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
    return fdm


def jsbsim_c172p_at(h_m: float, v_mps: float):
    """JSBSim's c172p trimmed at h, TAS and its FGLinearization about that trim."""
    fdm = jsbsim_c172p_trimmed(h_m, v_mps)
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


PULSE_S = (1.0, 2.0)
"""The elevator pulse that starts the flown phugoid (s of sim time)."""
FLOWN_S = 160.0
FIT_FROM_S = 10.0
"""The fit starts here, the short period long gone (s)."""


def _damped_oscillation(t_s: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """(ωd rad/s, ζ) of the least-squares fit y ≈ c + k·t + a·e^(−σt)·cos(ωd·t + φ), ζ = σ/√(σ² + ωd²);
    started from the linear phugoid's ωd with seven phases, the best kept."""

    def model(t, c, k, a, sigma, wd, phase):
        return c + k * t + a * np.exp(-sigma * t) * np.cos(wd * t + phase)

    fits = []
    for phase in np.linspace(-3.0, 3.0, 7):
        try:
            p, _ = curve_fit(
                model, t_s, y, p0=[np.mean(y), 0.0, np.ptp(y) / 2, 0.03, 0.257, phase], maxfev=20000
            )
        except RuntimeError:
            continue
        fits.append((float(np.sum((model(t_s, *p) - y) ** 2)), p))
    *_, sigma, wd, _ = min(fits, key=lambda f: f[0])[1]
    return float(wd), float(sigma / np.hypot(sigma, wd))


def test_the_flown_phugoid_against_jsbsims_flown_c172p(session: zenoh.Session, tmp_path: Path) -> None:
    """Both flown, nonlinear, from a level trim at 1000 m and 50 m/s: a 1 s elevator pulse, then the throttle
    and stick left alone for 160 s; the pitch attitude's phugoid fitted from 10 s on. Measured: ωd 0.2580
    vs 0.2570 rad/s, ζ 0.0996 vs 0.1003. So the flown phugoids agree within 1 % where the linearisations
    differ by 7 % in damping (ours 0.096, JSBSim's FGLinearization 0.103, the test above), and each
    linearisation is off its own flight by a few per cent, in opposite directions: JSBSim's flies 0.100
    against its linear 0.103 (0.101 with its altitude state, which the test above leaves out; its A
    matrix has no path from the propeller's rpm to the forces, and its rpm state's pole is at −0.002
    1/s), ours flies 0.0996 against its linear 0.096 (with the altitude; what makes up the gap is not
    established). Tolerances: 1 % on ωd, 3 % on ζ (the fit of a lightly damped oscillation over four
    periods; our 500 and 120 Hz runs fit the same to four figures)."""
    fdm = jsbsim_c172p_trimmed(H_M, V_MPS)
    pulse_norm = 0.05
    theta = []
    for _ in range(round(FLOWN_S / fdm.get_delta_t())):
        t = fdm.get_sim_time()
        fdm["fcs/elevator-cmd-norm"] = pulse_norm if PULSE_S[0] <= t < PULSE_S[1] else 0.0
        fdm.run()
        theta.append((fdm.get_sim_time(), fdm["attitude/theta-rad"]))
    t_theirs, theta_theirs = np.array(theta).T

    script = tmp_path / "pulse.toml"
    script.write_text(
        f'[[input]]\naxis = "stick_pitch"\nshape = "pulse"\namplitude = {pulse_norm}\n'
        f"width_s = {PULSE_S[1] - PULSE_S[0]}\nat_s = {PULSE_S[0]}\n"
    )
    config = SimConfig(
        aircraft="c172", altitude_m=H_M, tas_mps=V_MPS, rate_hz=120.0, mode="fast", duration_s=FLOWN_S,
        pilot=str(script), run="phugoid-vs-jsbsim",
    )  # fmt: skip
    states = fly_and_collect(session, config, {"state": messages.State})[1]["state"]
    t_ours = np.array([s.t_ns for s in states]) * 1e-9
    theta_ours = np.array([s.euler_rad[1] for s in states])

    fitted = []
    for t, y in ((t_ours, theta_ours), (t_theirs, theta_theirs)):
        late = t > FIT_FROM_S
        fitted.append(_damped_oscillation(t[late] - FIT_FROM_S, y[late]))
    (wd, zeta), (wd_j, zeta_j) = fitted
    print(f"flown phugoid: ours wd {wd:.4f} rad/s, zeta {zeta:.4f}; JSBSim wd {wd_j:.4f}, zeta {zeta_j:.4f}")
    assert wd == pytest.approx(wd_j, rel=0.01)
    assert zeta == pytest.approx(zeta_j, rel=0.03)
