"""Linearisation: derivatives against Nelson and the model's own coefficients, axes, transfer functions,
and the linear model's response against the nonlinear simulation's for small inputs over 10 s."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm

from simulator.aircraft import load_aircraft
from simulator.airframe import step
from simulator.atmosphere import isa
from simulator.linearise import Coordinates, linearise, stability_derivatives
from simulator.messages import Controls
from simulator.trim import FlightCondition, trim, trim_straight_level

NAVION = load_aircraft("navion")
F16 = load_aircraft("f16")
U0_MPS = 176 * 0.3048  # Nelson's reference condition: sea level, 176 ft/s
SEA_LEVEL_M = 10.0  # Nelson's "sea level", with the wheels clear of the runway (h = 0): ρ 0.1 % below ρ0
FT = 0.3048
NAVION_TRIM = trim_straight_level(NAVION, SEA_LEVEL_M, U0_MPS)


def test_navion_dimensional_derivatives_against_nelson() -> None:
    """Nelson App. B (REFERENCES.md), converted to SI. Tolerance 3 %: Nelson's figures are rounded to
    2-4 digits and his reference trim is at α = 0 where ours is at −0.05° (W/(q̄S) = 0.406 vs CL0 0.41).
    Yv differs by the model's form and is checked against that form below, Xu against both."""
    d = {k: v.value for k, v in stability_derivatives(NAVION, NAVION_TRIM).items()}
    nelson = {
        "Zu": -0.369, "Zw": -2.02, "Xw": 0.036, "Mw": -0.05 / FT, "Mwdot": -0.0051 / FT, "Mq": -2.05,
        "Lp": -8.402, "Lr": 2.193, "Np": -0.3498, "Nr": -0.7605,
        "Lv": -15.982 / U0_MPS, "Nv": 4.495 / U0_MPS,
    }  # fmt: skip
    for name, value in nelson.items():
        assert d[name] == pytest.approx(value, rel=0.03), name
    # Xu: Nelson's −2 CD0 q̄S/(m u0) (the Navion's thrust does not change with speed) and his −0.045
    qs = 0.5 * isa(SEA_LEVEL_M).density_kgm3 * U0_MPS**2 * NAVION.wing_area_m2
    cd = NAVION.cd_p_nd + NAVION.cd_k_nd * NAVION.cl0_nd**2
    assert d["Xu"] == pytest.approx(-2.0 * cd * qs / (NAVION.mass_kg * U0_MPS), rel=0.01)
    assert d["Xu"] == pytest.approx(-0.045, rel=0.03)
    # Yv: the drag acts along −V, so the side force per β is (CYβ − CD) q̄S (Nelson: CYβ alone)
    assert d["Yv"] * U0_MPS == pytest.approx((NAVION.cy_beta_per_rad - cd) * qs / NAVION.mass_kg, rel=0.01)


def test_nondimensional_derivatives_recover_the_model_coefficients() -> None:
    """The Navion is linear in its coefficients, so the nondimensional forms are its data: to 1e-6 for
    the pitch ones; 1 % for roll and yaw, whose stability axes at the trim α (−0.044°) mix the body
    p and r derivatives by sin α (Clp sin α / Clr = 0.3 %, measured 0.23 % on Cl_rhat)."""
    d = {v.nd_name: v.nd_value for v in stability_derivatives(NAVION, NAVION_TRIM).values()}
    m = NAVION
    for name, value in (("Cm_alpha", m.cm_alpha_per_rad), ("Cm_qhat", m.cm_qhat_nd),
                        ("Cm_de", m.cm_de_per_rad)):  # fmt: skip
        assert d[name] == pytest.approx(value, rel=1e-6), name
    for name, value in (("Cl_phat", m.croll_phat_nd), ("Cl_rhat", m.croll_rhat_nd),
                        ("Cl_da", m.croll_da_per_rad), ("Cn_beta", m.cn_beta_per_rad),
                        ("Cn_rhat", m.cn_rhat_nd), ("Cn_dr", m.cn_dr_per_rad),
                        ("Cl_beta", m.croll_beta_per_rad)):  # fmt: skip
        assert d[name] == pytest.approx(value, rel=0.01), name


@pytest.mark.parametrize("tas_mps", [30.0, 45.0, 60.0])
def test_the_c172s_side_force_rate_derivatives_are_its_tables_at_the_trim_alpha(tas_mps: float) -> None:
    """CYp and CYr (the C172's, JSBSim's c172p tables in α; body axes) come back from the linearisation
    in stability axes, rotated by the trim α: Cy_phat = CYp cos α + CYr sin α, Cy_rhat = CYr cos α − CYp
    sin α (the side force is linear in p̂ and r̂, and the drag along −V does not depend on them), with
    CYp and CYr the tables' values at that α (``AlphaTables.at``, against the generated forces' own
    lookup): at 30 m/s (α 0.15 rad) beyond the last breakpoint and at 60 m/s (−0.006 rad) before the
    first, both held; at 45 m/s (0.036 rad) between the two."""
    c172 = load_aircraft("c172")
    result = trim_straight_level(c172, 1000.0, tas_mps)
    d = {v.nd_name: v.nd_value for v in stability_derivatives(c172, result).values()}
    ca, sa = math.cos(result.alpha_rad), math.sin(result.alpha_rad)
    tables = c172.alpha_tables.at(result.alpha_rad)
    cyp, cyr = tables["cy_phat_nd"], tables["cy_rhat_nd"]
    assert c172.cy_phat_nd == c172.cy_rhat_nd == 0.0  # the file gives them as tables only
    assert cyp < 0.0 < cyr
    assert d["Cy_phat"] == pytest.approx(cyp * ca + cyr * sa, rel=1e-6)
    assert d["Cy_rhat"] == pytest.approx(cyr * ca - cyp * sa, rel=1e-6)


def test_body_and_stability_axes_give_the_same_modes() -> None:
    for model, result in ((NAVION, NAVION_TRIM), (F16, trim_straight_level(F16))):
        body = np.sort_complex(np.linalg.eigvals(linearise(model, result, "body").a))
        stab = np.sort_complex(np.linalg.eigvals(linearise(model, result, "stability").a))
        assert np.allclose(body, stab, rtol=1e-5, atol=1e-7)


def test_labels_and_step_convergence() -> None:
    lin = linearise(F16, trim_straight_level(F16), "stability")
    assert lin.states[:10] == ("V", "alpha", "beta", "p_s", "q", "r_s", "phi", "theta", "psi", "h")
    assert lin.states[10:] == ("elevator_position", "aileron_position", "rudder_position", "engine_power")
    assert lin.state_units[0] == "m/s" and lin.state_units[-1] == "%"
    assert lin.inputs == ("elevator", "aileron", "rudder", "throttle")
    assert lin.a.shape == (14, 14) and lin.b.shape == (14, 4) and lin.c.shape == (14, 14)
    # the actuators: ẋ = (δ_cmd − x)/τ exactly
    k = lin.states.index("elevator_position")
    assert lin.a[k, k] == pytest.approx(-20.2, rel=1e-6) and lin.b[k, 0] == pytest.approx(20.2, rel=1e-6)
    # outputs are the states where they coincide
    assert np.allclose(lin.c[lin.outputs.index("q"), :], np.eye(14)[lin.states.index("q")], atol=1e-6)
    assert lin.longitudinal().states == ("V", "alpha", "q", "theta", "elevator_position", "engine_power")
    assert lin.lateral().states == ("beta", "p_s", "r_s", "phi", "aileron_position", "rudder_position")
    with pytest.raises(ValueError, match="no state named 'x'"):
        lin.subset(["x"])
    with pytest.raises(ValueError, match="axes must be"):
        linearise(F16, trim_straight_level(F16), "wind")


def test_transfer_functions_and_frequency_response() -> None:
    """θ/δe of the Navion: poles = the longitudinal eigenvalues; the frequency response equals
    C (jωI − A)⁻¹ B + D evaluated directly; the static gain of q/δe is 0 (q → 0 in a steady state)."""
    lon = linearise(NAVION, NAVION_TRIM, "stability").longitudinal()
    tf = lon.transfer_function("theta", "elevator")
    assert np.allclose(np.sort_complex(tf.poles), np.sort_complex(np.linalg.eigvals(lon.a)), rtol=1e-6)
    omega = np.array([0.1, 1.0, 3.6, 10.0])
    gain, phase = lon.frequency_response("theta", "elevator", omega)
    i, j = lon.outputs.index("theta"), lon.inputs.index("elevator")
    n = len(lon.states)
    direct = [
        (lon.c[i] @ np.linalg.solve(1j * w * np.eye(n) - lon.a, lon.b[:, j]) + lon.d[i, j]) for w in omega
    ]
    assert np.allclose(gain, np.abs(direct), rtol=1e-6)
    assert np.allclose(np.exp(1j * phase), np.exp(1j * np.angle(direct)), atol=1e-6)
    q_tf = lon.transfer_function("q", "elevator")
    assert abs(q_tf.num[-1]) < 1e-9 * np.max(np.abs(q_tf.num))
    nz = lon.transfer_function("n_z", "elevator")
    assert nz.num.size > 1
    with pytest.raises(ValueError, match="no output named 'nz'"):
        lon.transfer_function("nz", "elevator")


def _responses(model, result, input_index: int, amplitude: float, dt: float = 0.01, duration: float = 10.0):
    """Linear (exact zero-order-hold discretisation) and nonlinear (RK4) responses to a 1 s + 1 s doublet."""
    lin = linearise(model, result, "stability")
    coords = Coordinates(model, result, "stability")
    n = len(lin.states)
    m = np.zeros((n + 4, n + 4))
    m[:n, :n], m[:n, n:] = lin.a * dt, lin.b * dt
    e = expm(m)
    ad, bd = e[:n, :n], e[:n, n:]
    x, z = result.state, np.zeros(n)
    c0 = np.array([result.controls.elevator_rad, result.controls.aileron_rad, result.controls.rudder_rad,
                   result.controls.throttle])  # fmt: skip
    linear, nonlinear = [], []
    for k in range(round(duration / dt)):
        t = k * dt
        du = np.zeros(4)
        du[input_index] = amplitude if t < 1.0 else (-amplitude if t < 2.0 else 0.0)
        c = c0 + du
        x = step(model, x, Controls(elevator_rad=c[0], aileron_rad=c[1], rudder_rad=c[2], throttle=c[3]), dt)
        z = ad @ z + bd @ du
        linear.append(z.copy())
        nonlinear.append(coords.from_state(x) - lin.x0)
    return lin, np.array(linear), np.array(nonlinear)


CHANNEL_STATES = {0: ("V", "alpha", "q", "theta", "h"), 1: ("beta", "p_s", "r_s", "phi", "psi"),
                  2: ("beta", "p_s", "r_s", "phi", "psi")}  # fmt: skip


@pytest.mark.parametrize(
    ("aircraft", "input_index", "amplitude", "tolerance"),
    [("navion", 0, 0.01, 0.05), ("navion", 1, 0.01, 0.01), ("navion", 2, 0.01, 0.01),
     ("f16", 0, 0.002, 0.06), ("f16", 1, 0.005, 0.01), ("f16", 2, 0.005, 0.01)],
)  # fmt: skip
def test_linear_response_matches_the_nonlinear_simulation(
    aircraft: str, input_index: int, amplitude: float, tolerance: float
) -> None:
    """A doublet (+a for 1 s, −a for 1 s) on one surface, 10 s: max |linear − nonlinear| of each state of
    that channel over its peak |nonlinear| is within the tolerance. The difference is the second-order
    (nonlinear) part of the response, so it scales with the amplitude (checked for the F-16 elevator
    below). Measured: Navion elevator 0.57° → V 2.9 %, h 2 %, α, q, θ < 0.5 %; ailerons and rudder
    < 0.1 %; F-16 elevator 0.11° → V 5.5 %, h 1.5 %, others < 0.2 %; F-16 ailerons and rudder
    (0.29°) < 0.2 %."""
    model = NAVION if aircraft == "navion" else F16
    result = NAVION_TRIM if aircraft == "navion" else trim_straight_level(F16)
    lin, linear, nonlinear = _responses(model, result, input_index, amplitude)
    for name in CHANNEL_STATES[input_index]:
        k = lin.states.index(name)
        peak = np.max(np.abs(nonlinear[:, k]))
        assert peak > 0.0
        assert np.max(np.abs(linear[:, k] - nonlinear[:, k])) < tolerance * peak, name


def test_linear_nonlinear_difference_is_second_order() -> None:
    """F-16 elevator doublet at 0.002 and 0.01 rad: the relative difference grows with the amplitude,
    about in proportion (the nonlinear terms are quadratic): the ratio is 4-6 for a 5x amplitude."""
    result = trim_straight_level(F16)

    def relative(amplitude: float) -> float:
        lin, linear, nonlinear = _responses(F16, result, 0, amplitude)
        k = lin.states.index("V")
        return np.max(np.abs(linear[:, k] - nonlinear[:, k])) / np.max(np.abs(nonlinear[:, k]))

    assert 4.0 < relative(0.01) / relative(0.002) < 6.0


def test_linearisation_about_a_turn() -> None:
    """About a 30° banked turn the longitudinal and lateral sets couple (θ̇ = q cos φ − r sin φ depends on
    φ), and the modes stay near those of the level trim (the flight condition changes a little)."""
    result = trim(NAVION, FlightCondition(SEA_LEVEL_M, U0_MPS, bank_rad=math.radians(30.0)))
    lin = linearise(NAVION, result, "stability")
    assert abs(lin.a[lin.states.index("theta"), lin.states.index("phi")]) > 1e-2  # lateral → pitch
    level = np.sort_complex(np.linalg.eigvals(linearise(NAVION, NAVION_TRIM, "stability").a))
    turning = np.sort_complex(np.linalg.eigvals(lin.a))
    assert np.max(np.abs(turning - level)[np.abs(level) > 1.0]) < 0.5
