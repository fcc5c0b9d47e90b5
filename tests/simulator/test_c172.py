"""The Cessna 172P (native TOML, data from JSBSim's c172p) with its piston engine and fixed-pitch
propeller: power balance, trim against JSBSim's own trim of c172p, a headless flight."""

from __future__ import annotations

import dataclasses
import math
import subprocess

import jsbsim
import msgspec
import numpy as np
import pytest
from helpers import FLIGHTLOOP, REPO

from simulator import airframe
from simulator.aircraft import load_aircraft, parse_aircraft
from simulator.atmosphere import RHO0_KGPM3, isa
from simulator.flaps import configured
from simulator.gear import rest_deflections
from simulator.messages import Controls
from simulator.propulsion import gagg_ferrar_lapse
from simulator.rigid_body import euler_to_quat
from simulator.trim import trim_straight_level

C172 = load_aircraft("c172")
PROP = C172.propeller


def _c172p() -> jsbsim.FGFDMExec:
    """JSBSim with its c172p loaded."""
    fdm = jsbsim.FGFDMExec(None)
    fdm.set_debug_level(0)
    assert fdm.load_model("c172p")
    return fdm


def _trim_c172p_level(fdm: jsbsim.FGFDMExec, tas_mps: float) -> None:
    """JSBSim's c172p trimmed level at 1000 m and ``tas_mps``, heading north, engine running."""
    fdm["ic/h-sl-ft"], fdm["ic/vt-fps"] = 1000.0 / 0.3048, tas_mps / 0.3048
    fdm["ic/gamma-deg"], fdm["ic/psi-true-deg"] = 0.0, 0.0
    fdm.run_ic()
    fdm["propulsion/set-running"] = -1
    fdm["fcs/mixture-cmd-norm"] = 1.0
    fdm["simulation/do_simple_trim"] = 1


@pytest.mark.parametrize("throttle", [0.05, 0.3, 0.7, 1.0])
@pytest.mark.parametrize("v_mps", [0.0, 5.0, 30.0, 55.0, 70.0])
def test_engine_power_equals_propeller_power(throttle: float, v_mps: float) -> None:
    """At the operating point the engine's shaft power equals CP(J) ρ n³ D⁵ (exact up to rounding,
    unless the propeller is held at its windmilling J), and the thrust is CT(J) ρ n² D⁴."""
    rho = isa(1000.0).density_kgm3
    n, thrust = PROP.operating_point(throttle, rho, v_mps)
    d = PROP.diameter_m
    j = v_mps / (n * d)
    engine_w = throttle * PROP.rated_power_w * gagg_ferrar_lapse(rho / RHO0_KGPM3) * n / PROP.rated_rps
    absorbed_w = np.interp(j, PROP.advance_ratio_nd, PROP.power_coefficient_nd) * rho * n**3 * d**5
    if j < PROP.windmill_advance_ratio_nd - 1e-12:
        assert absorbed_w == pytest.approx(engine_w, rel=1e-9)
    else:
        assert absorbed_w >= engine_w  # held at J_max: the engine cannot keep up with the airspeed
    assert thrust == pytest.approx(
        np.interp(j, PROP.advance_ratio_nd, PROP.thrust_coefficient_nd) * rho * n * n * d**4
    )


def test_propeller_static_figures_and_lapse() -> None:
    """Full throttle at rest at sea level: the 160 hp engine turns the 75 in propeller at about
    2170 rpm (a C172P's static rpm is 2300–2420 by its handbook; our constant-torque engine gives
    less) and gives about 1.5 kN; at 3000 m thrust falls with the Gagg–Ferrar power lapse."""
    n0, t0 = PROP.operating_point(1.0, isa(0.0).density_kgm3, 0.0)
    assert 2000.0 < n0 * 60.0 < 2400.0
    assert 1300.0 < t0 < 1800.0
    rho3 = isa(3000.0).density_kgm3
    _n3, t3 = PROP.operating_point(1.0, rho3, 0.0)
    # static: n² ∝ lapse/ρ, T ∝ ρ n² ∝ lapse
    assert t3 / t0 == pytest.approx(gagg_ferrar_lapse(rho3 / RHO0_KGPM3), rel=1e-9)
    assert PROP.operating_point(0.0, 1.2, 40.0) == (0.0, 0.0)
    # a fixed-pitch propeller speeds up with airspeed (it unloads), and never returns more thrust
    # power than the shaft gives it
    points = [(v, *PROP.operating_point(1.0, 1.2, v)) for v in (10.0, 20.0, 40.0, 60.0)]
    assert [n for _v, n, _t in points] == sorted(n for _v, n, _t in points)
    for v, n, t in points:
        shaft_w = PROP.rated_power_w * gagg_ferrar_lapse(1.2 / RHO0_KGPM3) * n / PROP.rated_rps
        assert 0.0 < t * v < 0.9 * shaft_w


def test_c172_trim_matches_jsbsim_c172p() -> None:
    """Our trim against JSBSim's ``do_simple_trim`` of its c172p (same data, same loading) at
    1000 m. Tolerances: α 0.1°, elevator 0.1°, rpm 2 %, throttle 0.15 (measured at 40, 50, 60 m/s: α
    0.02°, elevator 0.04°, rpm −0.2 %, +1.2 %, +1.2 %, throttle −0.07, −0.002, +0.13): our model
    linearises JSBSim's lift and drag tables and leaves out CLα̇. The rpm is the thrust the trim needs:
    before the elevator's and the sideslip's drag (CDδe, CDβ) were in it was −0.4 %, −1.3 %, −3.1 %
    (the elevator's drag 9 % of the whole at 50 m/s, 17 % at 60). The throttle is the engine: ours
    gives power in proportion to the throttle (constant torque), JSBSim's through its manifold pressure
    (throttle-plate and engine impedances), which gives more power at high throttle, less at low: at
    60 m/s it makes 113.5 hp at 0.77, ours at 0.90. The elevator's trim was 1.5° off before its moments
    were about JSBSim's reference point and in the propeller's slipstream."""
    fdm = _c172p()
    for v in (40.0, 50.0, 60.0):
        _trim_c172p_level(fdm, v)
        ours = trim_straight_level(C172, 1000.0, v)
        n_rps = PROP.operating_point(ours.controls.throttle, isa(1000.0).density_kgm3, ours.state[3])[0]
        assert math.degrees(ours.alpha_rad) == pytest.approx(fdm["aero/alpha-deg"], abs=0.1)
        assert math.degrees(ours.controls.elevator_rad) == pytest.approx(
            math.degrees(fdm["fcs/elevator-pos-rad"]), abs=0.1
        )
        assert ours.controls.throttle == pytest.approx(fdm["fcs/throttle-cmd-norm"], abs=0.15)
        assert n_rps * 60.0 == pytest.approx(fdm["propulsion/engine/engine-rpm"], rel=0.02)


def test_c172_lateral_trim_matches_jsbsim_c172ps() -> None:
    """JSBSim's full trim of its c172p holds its propeller's torque (−P/ω, clockwise seen from behind),
    its P-factor and its CG 1.34 in left of the centre line (the pilot in the left seat: the lift then
    rolls it left about the CG and the thrust yaws it left) with aileron, rudder and a little bank, at
    zero sideslip; ours the same from the same data ([propeller] rotation, p_factor_m_per_rad,
    thrust_offset_y_m and every position 0.034 m right of the CG). At 30, 40, 50, 60 m/s (1000 m),
    measured: aileron 1.553°, 0.802°, 0.559°, 0.446° against JSBSim's 1.581°, 0.803°, 0.550°, 0.438°;
    rudder −0.648°, −0.225°, −0.086°, −0.037° against −0.641°, −0.224°, −0.085°, −0.036°; bank within
    0.001° of its 0.118°, 0.072°, 0.043°, 0.026°. Tolerances 0.05°, 0.02°, 0.005°: the aileron's and the
    torque's power differ with the engines (our rpm within 1.2 % of its). With the torque alone the
    aileron was 0.69° at 30 m/s; without the P-factor the rudder −0.50°."""
    fdm = _c172p()
    for v in (30.0, 40.0, 50.0, 60.0):
        _trim_c172p_level(fdm, v)
        ours = trim_straight_level(C172, 1000.0, v)
        out = airframe.outputs(C172, ours.state, ours.controls)
        # their left aileron, trailing edge down rolling right, is ours with the sign turned
        aileron, rudder = -fdm["fcs/left-aileron-pos-rad"], fdm["fcs/rudder-pos-rad"]
        assert math.degrees(ours.controls.aileron_rad) == pytest.approx(math.degrees(aileron), abs=0.05)
        assert math.degrees(ours.controls.rudder_rad) == pytest.approx(math.degrees(rudder), abs=0.02)
        assert math.degrees(out.euler_rad[0]) == pytest.approx(fdm["attitude/phi-deg"], abs=0.005)
        assert abs(fdm["aero/beta-deg"]) < 1e-3 and abs(math.degrees(out.beta_rad)) < 1e-3


@pytest.mark.parametrize("throttle", [None, 0.0, 1.0])
def test_the_tails_slipstream_dynamic_pressure_is_jsbsims(throttle: float | None) -> None:
    """JSBSim's c172p trimmed level at 40, 50 and 60 m/s (1000 m), then at its trim throttle, idle or
    full: its elevator's and rudder's dynamic pressure (``aero/function/qbar-induced-psf``, the
    free stream plus twice the propeller's induced velocity) against ours from its density, airspeed
    along x and thrust (:meth:`FixedPitchPropeller.slipstream_dynamic_pressure_pa`), within 0.1 %
    (JSBSim's induced velocity is the same momentum theory; measured 6e-5); and our ratio to q̄ at our
    own trims within 0.03 of JSBSim's at its (measured 1.311/1.314, 1.219/1.230, 1.185/1.208: the
    engines differ, our trim throttle is within 0.08 of its)."""
    fdm = _c172p()
    for v in (40.0, 50.0, 60.0):
        _trim_c172p_level(fdm, v)
        if throttle is None:
            ours = airframe.outputs(C172, (trim := trim_straight_level(C172, 1000.0, v)).state, trim.controls)
            theirs = fdm["aero/function/qbar-induced-psf"] / fdm["aero/qbar-psf"]
            assert airframe.control_dynamic_pressure_ratio(C172, ours) == pytest.approx(theirs, abs=0.03)
            continue
        fdm["fcs/throttle-cmd-norm"] = throttle
        for _ in range(240):  # the engine settles at the new throttle (2 s at 120 Hz)
            fdm.run()
        rho = fdm["atmosphere/rho-slugs_ft3"] * 515.379
        u = fdm["velocities/u-aero-fps"] * 0.3048
        thrust = fdm["propulsion/engine/thrust-lbs"] * 4.448222
        expected = fdm["aero/function/qbar-induced-psf"] * 47.880259
        assert PROP.slipstream_dynamic_pressure_pa(rho, u, thrust) == pytest.approx(expected, rel=0.001)


@pytest.mark.parametrize(("beta_rad", "elevator_rad"), [(0.05, 0.1), (-0.05, -0.1), (0.08, -0.2)])
def test_the_drag_of_sideslip_and_elevator_is_jsbsims_cdbeta_and_cdde(
    beta_rad: float, elevator_rad: float
) -> None:
    """JSBSim's c172p adds CDbeta = 0.17 |β| and CDDe = 0.06 |δe| to its drag (along −V), whichever the
    sign: ours, against the same model without them, at 1000 m, 40 m/s, α 0.05 rad, to round-off."""
    u, v = 40.0 * math.cos(beta_rad), 40.0 * math.sin(beta_rad)
    x = (0.0, 0.0, -1000.0, u * math.cos(0.05), v, u * math.sin(0.05), 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    x = x + rest_deflections(C172.gear)
    controls = Controls(elevator_rad=elevator_rad, aileron_rad=0.0, rudder_rad=0.0, throttle=0.0)
    without = dataclasses.replace(C172, cd_beta_abs_per_rad=0.0, cd_de_abs_per_rad=0.0)
    drag = []
    for model in (C172, without):
        out = airframe.outputs(model, x, controls)
        along_v = -np.dot(out.force_aero_body_n, x[3:6]) / out.tas_mps
        drag.append(along_v / (out.qbar_pa * C172.wing_area_m2))
    assert drag[0] - drag[1] == pytest.approx(0.17 * abs(beta_rad) + 0.06 * abs(elevator_rad), rel=1e-9)


def _lift_and_drag(height_m: float, alpha_rad: float) -> tuple[float, float]:
    """Our CL and CD at ``height_m`` (CG above the runway), 35 m/s at ``alpha_rad`` with the wings
    level and the nose on the air path plus α (γ = 0), no rates, controls at zero."""
    u, w = 35.0 * math.cos(alpha_rad), 35.0 * math.sin(alpha_rad)
    x = (0.0, 0.0, -height_m, u, 0.0, w, *euler_to_quat(0.0, alpha_rad, 0.0), 0.0, 0.0, 0.0)
    x = x + rest_deflections(C172.gear)
    out = airframe.outputs(C172, x, Controls(elevator_rad=0.0, aileron_rad=0.0, rudder_rad=0.0, throttle=0.0))
    fx, _, fz = out.force_aero_body_n
    qs = out.qbar_pa * C172.wing_area_m2
    sin_a, cos_a = math.sin(alpha_rad), math.cos(alpha_rad)
    return (fx * sin_a - fz * cos_a) / qs, -(fx * cos_a + fz * sin_a) / qs


def test_c172_ground_effect_is_jsbsim_c172ps() -> None:
    """Near the runway our lift of α and induced drag change by JSBSim's own factors (kCLge, kCDge of
    aero/h_b-mac-ft) at the same CG height and attitude: same tables, same reference point, to 1e-5
    (1e-6 measured: our CG, hence the reference point's offset, is JSBSim's rounded to 0.01 in). From
    2 ft to 40 ft of CG height and α 0–10° (the pitch moves
    the reference point: 1.08 in aft of and 21.66 in above the CG)."""
    fdm = jsbsim.FGFDMExec(None)
    fdm.set_debug_level(0)
    assert fdm.load_model("c172p")
    far = {a: _lift_and_drag(300.0, math.radians(a)) for a in (0.0, 4.0, 10.0)}
    lifts = []
    for h_ft in (2.0, 5.0, 8.0, 15.0, 25.0, 40.0):
        for alpha_deg in (0.0, 4.0, 10.0):
            fdm["ic/h-agl-ft"], fdm["ic/vt-fps"] = h_ft, 35.0 / 0.3048
            fdm["ic/alpha-deg"], fdm["ic/gamma-deg"], fdm["ic/beta-deg"] = alpha_deg, 0.0, 0.0
            fdm.run_ic()
            assert fdm["attitude/theta-deg"] == pytest.approx(alpha_deg, abs=1e-6)
            cl, cd = _lift_and_drag(fdm["position/h-agl-ft"] * 0.3048, math.radians(alpha_deg))
            cl_far, cd_far = far[alpha_deg]
            assert cl / cl_far == pytest.approx(fdm["aero/function/kCLge"], abs=1e-5)
            cd_p = C172.cd_p_nd
            assert (cd - cd_p) / (cd_far - cd_p) == pytest.approx(fdm["aero/function/kCDge"], abs=1e-5)
            lifts.append(cl / cl_far)
    assert max(lifts) > 1.09 and min(lifts) == pytest.approx(1.0, abs=1e-12)  # the effect is there


def _jsbsim_with_flaps(fdm: jsbsim.FGFDMExec, flap_deg: float) -> None:
    """Run JSBSim's c172p until its flaps are at ``flap_deg`` (its kinematic takes 4 s for 0-30°)."""
    fdm["fcs/flap-cmd-norm"] = flap_deg / 30.0
    fdm["ic/h-sl-ft"], fdm["ic/vt-fps"], fdm["ic/gamma-deg"] = 1000.0 / 0.3048, 35.0 / 0.3048, 0.0
    fdm.run_ic()
    for _ in range(600):  # 5 s at its 120 Hz
        fdm.run()
    assert fdm["fcs/flap-pos-deg"] == pytest.approx(flap_deg, abs=1e-9)


def _coefficients(model, alpha_rad: float) -> tuple[float, float, float]:
    """Our CL, CD and Cm (about the CG) of ``model`` at 1000 m, 35 m/s, ``alpha_rad``, no rates, controls
    at zero."""
    u, w = 35.0 * math.cos(alpha_rad), 35.0 * math.sin(alpha_rad)
    x = (0.0, 0.0, -1000.0, u, 0.0, w, *euler_to_quat(0.0, alpha_rad, 0.0), 0.0, 0.0, 0.0)
    x = x + rest_deflections(model.gear)
    out = airframe.outputs(
        model, x, Controls(elevator_rad=0.0, aileron_rad=0.0, rudder_rad=0.0, throttle=0.0)
    )
    fx, _, fz = out.force_aero_body_n
    qs = out.qbar_pa * model.wing_area_m2
    sin_a, cos_a = math.sin(alpha_rad), math.cos(alpha_rad)
    cl, cd = (fx * sin_a - fz * cos_a) / qs, -(fx * cos_a + fz * sin_a) / qs
    return cl, cd, out.moment_aero_body_nm[1] / (qs * model.chord_m)


def test_c172_flaps_add_jsbsim_c172ps_lift_drag_and_moment() -> None:
    """The flaps' increments at 10, 20 and 30° and α 0, 4 and 8° against JSBSim's c172p at the same α
    (flaps run down to the deflection; no rates): lift its CLDf exactly; drag its CDDf and the change of
    its CDwbh(α, δf) within 0.001 (our K·CL² of the whole lift fits its table within 0.0006); pitching
    moment about the CG its total moment's change within 0.001 (0.0001 measured: its Cmdf about the
    reference point and the moment of the extra lift and drag there, simulator/flaps.py)."""
    fdm = jsbsim.FGFDMExec(None)
    fdm.set_debug_level(0)
    assert fdm.load_model("c172p")

    def jsbsim_at(alpha_deg: float) -> tuple[float, float, float]:
        fdm["ic/alpha-deg"] = alpha_deg
        fdm.run_ic()
        qs = fdm["aero/qbar-psf"] * fdm["metrics/Sw-sqft"]
        cd = (fdm["aero/coefficient/CDDf"] + fdm["aero/coefficient/CDwbh"]) / qs
        return (
            fdm["aero/coefficient/CLDf"] / qs,
            cd,
            fdm["moments/m-aero-lbsft"] / (qs * fdm["metrics/cbarw-ft"]),
        )

    alphas = (0.0, 4.0, 8.0)
    _jsbsim_with_flaps(fdm, 0.0)
    clean = {a: jsbsim_at(a) for a in alphas}
    for flap_deg in (10.0, 20.0, 30.0):
        _jsbsim_with_flaps(fdm, flap_deg)
        for alpha_deg in alphas:
            theirs = np.subtract(jsbsim_at(alpha_deg), clean[alpha_deg])
            a = math.radians(alpha_deg)
            ours = np.subtract(_coefficients(configured(C172, flap_deg), a), _coefficients(C172, a))
            assert ours[0] == pytest.approx(theirs[0], abs=1e-9)
            assert ours[1] == pytest.approx(theirs[1], abs=1e-3)
            assert ours[2] == pytest.approx(theirs[2], abs=1e-3)
    assert ours[2] < -0.08  # 30°: the nose-down moment is there


def test_c172_trim_with_flaps_matches_jsbsim_c172p() -> None:
    """Level trim at 1000 m with the flaps at 10, 20 and 30°, 35 and 40 m/s, against JSBSim's
    ``do_simple_trim``: the tolerances of the clean trim's test (measured: α within 0.07°, elevator
    0.45°, throttle 0.056); the flaps lower the trim α by 3.8° at 35 m/s (JSBSim 3.6°)."""
    fdm = jsbsim.FGFDMExec(None)
    fdm.set_debug_level(0)
    assert fdm.load_model("c172p")
    for flap_deg in (10.0, 20.0, 30.0):
        _jsbsim_with_flaps(fdm, flap_deg)
        for v in (35.0, 40.0):
            fdm["ic/vt-fps"], fdm["ic/alpha-deg"] = v / 0.3048, 0.0
            fdm.run_ic()
            fdm["propulsion/set-running"] = -1
            fdm["fcs/mixture-cmd-norm"] = 1.0
            fdm["simulation/do_simple_trim"] = 1
            ours = trim_straight_level(configured(C172, flap_deg), 1000.0, v)
            assert math.degrees(ours.alpha_rad) == pytest.approx(fdm["aero/alpha-deg"], abs=0.3)
            assert math.degrees(ours.controls.elevator_rad) == pytest.approx(
                math.degrees(fdm["fcs/elevator-pos-rad"]), abs=1.5
            )
            assert ours.controls.throttle == pytest.approx(fdm["fcs/throttle-cmd-norm"], abs=0.08)
    clean = trim_straight_level(C172, 1000.0, 35.0)
    full = trim_straight_level(configured(C172, 30.0), 1000.0, 35.0)
    assert math.degrees(clean.alpha_rad - full.alpha_rad) == pytest.approx(3.8, abs=0.1)


@pytest.mark.parametrize("step", ["elevator", "flaps"])
def test_c172_responses_to_an_elevator_step_and_to_lowering_the_flaps_are_jsbsims(step: str) -> None:
    """Level at 1000 m, 40 m/s, trimmed by each; at 1 s JSBSim's c172p gets elevator-cmd-norm 0.05 (its
    elevator 1.15° down) or its flap lever to 30°, ours the same elevator or lever (its kinematic,
    Flaps.moved), controls fixed otherwise, both at JSBSim's 120 Hz (ours RK4). Every 0.5 s to 8 s the
    changes in pitch, height, airspeed and α against JSBSim's: within 0.2°, 0.5 m, 0.15 m/s and
    0.05° (measured 0.11°, 0.16 m, 0.06 m/s, 0.005° on the elevator; 0.06°, 0.03 m, 0.07 m/s, 0.008° on
    the flaps; JSBSim pitches 5.3° down and sinks 16 m after the elevator step, rises 8 m after the
    flaps). These took the moments about JSBSim's reference point in body axes (the lift's forward
    component at α, 0.55 m above the CG: the moment's slope −1.97/rad at α 0–4°, against the −1.78 of
    the transfer linearised along −z we had, which pitched the flapped C172 down 1.9° where JSBSim
    goes 0.6°) and the elevator in the slipstream (JSBSim's qbar-induced, 1.31 q̄ here; without it the
    elevator step pitched 18 % less)."""
    fdm = _c172p()
    _trim_c172p_level(fdm, 40.0)

    def theirs() -> np.ndarray:
        pitch, height = fdm["attitude/theta-deg"], fdm["position/h-sl-ft"] * 0.3048
        return np.array([pitch, height, fdm["velocities/vt-fps"] * 0.3048, fdm["aero/alpha-deg"]])

    def ours(x: tuple, controls: Controls) -> np.ndarray:
        out = airframe.outputs(C172, x, controls)
        return np.array([math.degrees(out.euler_rad[1]), -x[2], out.tas_mps, math.degrees(out.alpha_rad)])

    trim = trim_straight_level(C172, 1000.0, 40.0)
    dt, x, flap, elevator_0 = fdm.get_delta_t(), trim.state, 0.0, fdm["fcs/elevator-pos-rad"]
    start_theirs, start_ours = theirs(), ours(x, trim.controls)
    worst = np.zeros(4)
    for k in range(round(8.0 / dt)):
        if k * dt >= 1.0:
            fdm["fcs/elevator-cmd-norm" if step == "elevator" else "fcs/flap-cmd-norm"] = (
                0.05 if step == "elevator" else 1.0
            )
        fdm.run()
        lever = math.radians(30.0) if step == "flaps" and k * dt >= 1.0 else 0.0
        elevator = trim.controls.elevator_rad + fdm["fcs/elevator-pos-rad"] - elevator_0
        controls = msgspec.structs.replace(trim.controls, elevator_rad=elevator, flap_rad=flap)
        x = airframe.step(C172, x, controls, dt)
        flap = C172.flaps.moved(flap, lever, dt)
        if (k + 1) % 60 == 0:
            controls = msgspec.structs.replace(controls, flap_rad=flap)
            difference = (ours(x, controls) - start_ours) - (theirs() - start_theirs)
            worst = np.maximum(worst, np.abs(difference))
    print(step, "worst pitch, height, speed, alpha differences:", worst.round(3))
    assert np.all(worst < [0.2, 0.5, 0.15, 0.05])
    assert abs(theirs()[0] - start_theirs[0]) > 0.5 and abs(theirs()[1] - start_theirs[1]) > 5.0


LATERAL_BOUNDS = {
    ("aileron", 0.0): (0.3, 0.3, 0.12, 0.16, 0.16),
    ("rudder", 0.0): (0.2, 0.2, 0.22, 0.3, 0.26),
    ("aileron", 30.0): (0.28, 0.33, 0.1, 0.12, 0.12),
    ("rudder", 30.0): (0.22, 0.18, 0.22, 0.27, 0.25),
}
"""Bounds of the lateral responses' differences to JSBSim's (bank, heading, sideslip deg; roll and yaw
rate deg/s) by surface and flaps (deg), about 1.5 times what they measure (test docstring; the model
with CYp, CYr and Clr constants at the cruise α fails the clean aileron's bank, roll and yaw rate
bounds; without the products of inertia, the clean aileron's sideslip and rates)."""


@pytest.mark.parametrize(("surface", "flap_deg"), list(LATERAL_BOUNDS))
def test_c172_responses_to_an_aileron_and_a_rudder_doublet_against_jsbsim(
    surface: str, flap_deg: float
) -> None:
    """Level at 1000 m, 40 m/s clean and 35 m/s with the flaps at 30°, trimmed by each; JSBSim's c172p
    gets a doublet of ±0.2 on its aileron or rudder command (1 s each way from 1 s: its left aileron
    +3.0°/−4.0°, its rudder ±3.2°), ours the same surface positions (its aileron_rad is JSBSim's left
    aileron with the sign turned: Clδa −0.229 against +0.229), both at JSBSim's 120 Hz (ours RK4).
    Every 0.5 s to 8 s the changes in bank, heading, sideslip, roll and yaw rate against JSBSim's,
    within ``LATERAL_BOUNDS``. Measured, clean: aileron 0.15°, 0.12°, 0.06°, 0.10°/s, 0.08°/s (JSBSim's
    bank is −18.8° at 8 s); rudder 0.14°, 0.10°, 0.10°, 0.18°/s, 0.14°/s (the Dutch roll: 3.7° of
    sideslip at 3.5 s). Flaps 30: aileron 0.14°, 0.16°, 0.07°, 0.08°/s, 0.06°/s; rudder 0.12°, 0.13°,
    0.09°, 0.14°/s, 0.14°/s. The propeller's gyroscopic moment is left out of ours here: JSBSim's is
    +ω × H, the sign turned (see the comment below); with ours, −ω × H, the rudder doublet's bank is
    0.23° off (clean and flaps 30), with JSBSim's sign 0.10° (0.14° and 0.12° without it), so JSBSim
    does fly that sign, at our magnitude. Before the propeller's torque and P-factor and the CG off the
    centre line (which trim out, and couple lift into roll): clean aileron 0.16°, 0.15°, 0.06°, 0.10°/s,
    0.09°/s, rudder 0.09°, 0.12°, 0.12°, 0.16°/s, 0.15°/s; flaps-30 aileron 0.14°, 0.21°, 0.06°,
    0.08°/s, 0.07°/s, rudder 0.09°, 0.10°, 0.11°, 0.14°/s, 0.14°/s. Before the sideslip's and the elevator's
    drag (CDβ, CDδe): clean aileron 0.17°, 0.20°, 0.07°, 0.11°/s, 0.10°/s, rudder 0.13°, 0.13°, 0.14°,
    0.18°/s, 0.17°/s; flaps-30 aileron 0.18°, 0.22°, 0.06°, 0.08°/s, 0.07°/s, rudder 0.14°, 0.12°,
    0.14°, 0.18°/s, 0.16°/s.
    How the model got there (aileron; rudder), clean: with CYp, CYr and Clr
    constants at the cruise α (the trim α here is 0.06 rad, where JSBSim's Clr table is 40 % higher)
    and no products of inertia 0.91°, 0.25°, 0.14°, 0.27°/s, 0.23°/s (0.23°, 0.14°, 0.10°, 0.45°/s,
    0.15°/s); before CYp and CYr were in 1.03°, 0.29°, 0.23°, 0.33°/s, 0.36°/s (0.25°, 0.23°, 0.18°,
    0.52°/s, 0.25°/s). Flaps 30, with the constants and no products: 0.14°, 0.10°, 0.10°, 0.11°/s,
    0.15°/s (0.17°, 0.12°, 0.15°, 0.18°/s, 0.18°/s), the bank and heading closer than with the tables
    (at α 0.031 rad their Clr is 10 % above the constant): something else not traced (JSBSim's CLα̇,
    P-factor, propeller torque and gyroscopic moment, its CG 1.34 in left of the centre line, all
    left out of ours) made up for it; before the flaps changed CYβ, CYp, CYr and Clr: 1.53°, 0.74°,
    0.24°, 0.40°/s, 0.39°/s (0.27°, 0.19°, 0.22°, 0.43°/s, 0.25°/s)."""
    fdm = _c172p()
    # JSBSim's c172p adds its propeller's gyroscopic moment as +ω × H (prop_75in2f has no version above
    # 1), ours as −ω × H; compared without it (tests/simulator/test_propulsion.py checks ours)
    spinless = dataclasses.replace(C172, propeller=dataclasses.replace(PROP, polar_inertia_kgm2=0.0))
    speed_mps, model = (40.0, spinless) if flap_deg == 0.0 else (35.0, configured(spinless, flap_deg))
    if flap_deg:
        _jsbsim_with_flaps(fdm, flap_deg)
    _trim_c172p_level(fdm, speed_mps)

    def theirs() -> np.ndarray:
        return np.array([
            fdm["attitude/phi-deg"], fdm["attitude/psi-deg"], fdm["aero/beta-deg"],
            math.degrees(fdm["velocities/p-rad_sec"]), math.degrees(fdm["velocities/r-rad_sec"]),
        ])  # fmt: skip

    def ours(x: tuple, controls: Controls) -> np.ndarray:
        out = airframe.outputs(model, x, controls)
        phi, _, psi = (math.degrees(a) for a in out.euler_rad)
        return np.array([phi, psi, math.degrees(out.beta_rad), math.degrees(x[10]), math.degrees(x[12])])

    trim = trim_straight_level(model, 1000.0, speed_mps)
    dt, x = fdm.get_delta_t(), trim.state
    aileron_0, rudder_0 = fdm["fcs/left-aileron-pos-rad"], fdm["fcs/rudder-pos-rad"]
    start_theirs, start_ours = theirs(), ours(x, trim.controls)
    worst, swing = np.zeros(5), np.zeros(5)
    for k in range(round(8.0 / dt)):
        t = k * dt
        fdm[f"fcs/{surface}-cmd-norm"] = 0.2 if 1.0 <= t < 2.0 else (-0.2 if 2.0 <= t < 3.0 else 0.0)
        fdm.run()
        controls = msgspec.structs.replace(
            trim.controls,
            aileron_rad=trim.controls.aileron_rad - (fdm["fcs/left-aileron-pos-rad"] - aileron_0),
            rudder_rad=trim.controls.rudder_rad + (fdm["fcs/rudder-pos-rad"] - rudder_0),
        )
        x = airframe.step(model, x, controls, dt)
        if (k + 1) % 60 == 0:
            change_theirs, change_ours = theirs() - start_theirs, ours(x, controls) - start_ours
            difference = change_ours - change_theirs
            difference[1] = math.remainder(difference[1], 360.0)  # heading through north
            worst = np.maximum(worst, np.abs(difference))
            swing = np.maximum(swing, np.abs(change_theirs))
    print(surface, flap_deg, "worst bank, heading, sideslip, p, r differences:", worst.round(3))
    assert np.all(worst < LATERAL_BOUNDS[surface, flap_deg])
    assert swing[0] > 4.0 and swing[2] > 1.0  # both aircraft did roll and sideslip


def test_flaps_are_refused_where_there_are_none_or_beyond_their_range() -> None:
    for model, deg, message in (
        (load_aircraft("navion"), 10.0, "Navion.*has no flaps"),
        (C172, 40.0, "Cessna 172P: flap deflection 40 deg is outside 0-30 deg"),
        (C172, -5.0, "outside 0-30 deg"),
        (C172, math.nan, "must be a number of degrees"),
    ):
        with pytest.raises(ValueError, match=message):
            configured(model, deg)
    assert configured(C172, 0.0) is C172


def test_c172_holds_its_trim_for_a_minute() -> None:
    """Trimmed at 1000 m, 50 m/s and left alone for 60 s (RK4, 2 ms) the aircraft stays within 0.5 m
    and 0.05 m/s of its trim (the trim residual is < 1e-6; modes are all stable)."""
    trim = trim_straight_level(C172)
    x = trim.state
    for _ in range(30_000):
        x = airframe.step(C172, x, trim.controls, 0.002)
    assert -x[2] == pytest.approx(1000.0, abs=0.5)
    assert math.hypot(*x[3:6]) == pytest.approx(50.0, abs=0.05)


def test_c172_flies_headless(endpoint: str) -> None:
    done = subprocess.run(
        [*FLIGHTLOOP, "fly", "--aircraft", "c172", "--headless", "--fast", "--duration", "2", "--rate", "100",
         "--bus", endpoint],
        cwd=REPO, capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert "flew 2 s: 200 ticks" in done.stdout


def _c172_text() -> str:
    return (REPO / "simulator" / "data" / "aircraft" / "c172.toml").read_text(encoding="utf-8")


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ("diameter_m = 1.905", "diameter_m = -1.905", "[propeller] propeller diameter_m must be positive"),
        ("rated_speed_rpm = 2700.0\n", "", "missing key propeller.rated_speed_rpm"),
        ("advance_ratio_nd = [0.0, 0.1,", "advance_ratio_nd = [0.0, 0.0,", "must start at 0 and increase"),
        ("advance_ratio_nd = [", "advance_ratio_nd = ['x', ", "propeller.advance_ratio_nd must be an array"),
        ("[propeller]", "[propulsion]\nmax_power_w = 1.0\n[propeller]", "either [propulsion]"),
        ("stiffness_npm = 26269.0", "stiffness_npm = -1.0", "[gear.nose] gear leg 'nose': stiffness_npm"),
        ("steer_max_rad = 0.174533", "steer = 0.174533", "unknown key(s) gear.nose.steer"),
        ("[structure.tail_skid]\nx_m", "[structure.tail_skid]\nxx_m", "structure.tail_skid"),
        ("max_sink_rate_mps = 4.0", "max_sink_rate_mps = 'fast'", "ground.max_sink_rate_mps must be"),
        (
            "height_over_span_nd = [0.0, 0.1,",
            "height_over_span_nd = [0.0, 0.0,",
            "[ground_effect] ground effect heights must start at >= 0 and increase",
        ),
        (
            "lift_factor_nd = [1.203, ",
            "lift_factor_nd = [",
            "[ground_effect] ground effect tables need the same",
        ),
        (
            "drag_factor_nd = [0.48,",
            "drag_factor_nd = ['low',",
            "ground_effect.drag_factor_nd must be an array",
        ),
        ("\nz_m = -0.550164", "\nzz_m = -0.550164", "unknown key(s) ground_effect.zz_m"),
        ("moment_reference_z_m = -0.5", "moment_reference_z_m = 'up' #", "aero.moment_reference_z_m must be"),
        ("tail_in_slipstream = true", "tail_in_slipstream = 1", "propeller.tail_in_slipstream must be true"),
        ('rotation = "clockwise"', 'rotation = "widdershins"', "propeller.rotation must be 'clockwise' or"),
        ("p_factor_m_per_rad = 0.127", "p_factor_m_per_rad = -0.1", "p_factor_m_per_rad must be ≥ 0"),
        (
            "thrust_offset_y_m = 0.034047",
            "thrust_offset_y_m = 'left'",
            "propeller.thrust_offset_y_m must be a",
        ),
        ("deflection_deg = [0.0,", "deflection_deg = [5.0,", "[flaps] flap deflections must start at 0"),
        ("lift_nd = [0.0, 0.2,", "lift_nd = [0.2,", "[flaps] flap tables need the same length"),
        ("roll_rhat_nd = [0.0,", "roll_rhat_nd = [", "[flaps] flap tables need the same length"),
        ("roll_rhat_nd = [0.0,", "roll_rhat_nd = [true,", "flaps.roll_rhat_nd must be an array of numbers"),
        ("pitch_moment_nd = [0.0,", "pitch_moment_nd = ['up',", "flaps.pitch_moment_nd must be an array"),
        ("[flaps]\n", "[flaps]\ny_m = 0.0\n", "unknown key(s) flaps.y_m"),
        ("alpha_rad = [0.0, 0.094]", "alpha_rad = [0.094, 0.0]", "[aero_by_alpha] alpha_rad must be at"),
        ("croll_rhat_nd = [0.0798, 0.1869]", "croll_rhat_nd = [0.0798]", "croll_rhat_nd has 1 values for 2"),
        ("cy_phat_nd = [-0.075,", "cy_phat_nd = ['x',", "aero_by_alpha.cy_phat_nd must be an array"),
        ("[aero_by_alpha]\n", "[aero_by_alpha]\ncm_qhat_nd = [1.0, 2.0]\n", "aero_by_alpha.cm_qhat_nd"),
        (
            "moment_reference_z_m = -0.550164\n",
            "moment_reference_z_m = -0.550164\ncy_phat_nd = -0.09\n",
            "cy_phat_nd given in both [aero] and [aero_by_alpha]",
        ),
    ],
)
def test_malformed_c172_sections_name_file_and_key(old: str, new: str, message: str) -> None:
    text = _c172_text()
    assert old in text
    with pytest.raises(ValueError) as error:
        parse_aircraft(text.replace(old, new, 1), source="bad.toml", key="bad")
    assert "bad.toml" in str(error.value)
    assert message in str(error.value)
