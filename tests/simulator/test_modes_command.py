"""``flightloop modes --tf``: h/δ and ψ/δ, the integrals of ḣ and ψ̇ of the decoupled sets (a free
integrator on the set's denominator), against ḣ/δ and r/δ, the body-axis kinematics and the nonlinear
simulation; every output the error message lists gives a transfer function."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy import signal

from simulator.aircraft import load_aircraft
from simulator.airframe import step
from simulator.cli import main
from simulator.linearise import OUTPUTS, Coordinates, linearise
from simulator.messages import Controls
from simulator.trim import trim_straight_level

NAVION = load_aircraft("navion")
U0_MPS = 176 * 0.3048  # Nelson's reference airspeed
SAFE_M = 1000.0  # high enough that a 10 s descent stays clear of the runway (at 10 m the wheels touch)


def _tfs(capsys: pytest.CaptureFixture, *args: str) -> tuple[dict, dict]:
    """(transfer functions by (output, input), the whole JSON) of ``flightloop modes ARGS --json``."""
    try:
        code = main(["modes", *args, "--json"])
    except SystemExit as exit_:
        code = exit_.code
    out, err = capsys.readouterr()
    assert code == 0, err
    data = json.loads(out)
    return {(t["output"], t["input"]): t for t in data["transfer_functions"]}, data


def _response(sub, state: str, input_: str, s: complex) -> complex:
    """state/input of the linear (sub)model ``sub`` at s: (sI − A)⁻¹ B."""
    i, j = sub.states.index(state), sub.inputs.index(input_)
    return complex(np.linalg.solve(s * np.eye(len(sub.states)) - sub.a, sub.b[:, j])[i])


def _value(tf: dict, s: complex) -> complex:
    return np.polyval(tf["num"], s) / np.polyval(tf["den"], s)


@pytest.mark.parametrize("aircraft", ["navion", "f16"])
def test_h_and_psi_are_the_integrals_of_h_dot_and_r(capsys: pytest.CaptureFixture, aircraft: str) -> None:
    """h/δ = (ḣ/δ)/s: the same numerator, the denominator times s (den ends in 0, the rest the set's);
    ψ/δ = (r/δ)/(s cos θ0) at level trim (ψ̇ = r/cos θ). Units as the other outputs' (m/rad, rad/rad).
    Sign: a trailing-edge-down elevator gives a steady descent, throttle a steady climb. Before the fix
    every one of these numerators was [0]."""
    specs = ("h/elevator", "h_dot/elevator", "h/throttle", "h_dot/throttle", "psi/rudder", "r/rudder",
             "psi/aileron", "r/aileron")  # fmt: skip
    args = [aircraft] + (["--alt", "10", "--speed", str(U0_MPS)] if aircraft == "navion" else [])
    tfs, data = _tfs(capsys, *args, *(a for spec in specs for a in ("--tf", spec)))
    cos_theta0 = math.cos(data["trim"]["theta"]["value"])
    for integral, rate, gain in (("h", "h_dot", 1.0), ("psi", "r", 1.0 / cos_theta0)):
        inputs = ("elevator", "throttle") if integral == "h" else ("rudder", "aileron")
        for input_ in inputs:
            tf, of_rate = tfs[(integral, input_)], tfs[(rate, input_)]
            assert np.max(np.abs(tf["num"])) > 0.0, (integral, input_)
            assert tf["num"] == pytest.approx(np.multiply(of_rate["num"], gain), rel=1e-4), (integral, input_)
            assert tf["den"] == [*of_rate["den"], 0.0]
            assert tf["unit"] == ("m/" if integral == "h" else "rad/") + of_rate["unit"].split("/")[-1]
    # the steady climb rate per unit input, s h(s) at s → 0
    assert tfs[("h", "elevator")]["num"][-1] / tfs[("h", "elevator")]["den"][-2] < 0.0
    assert tfs[("h", "throttle")]["num"][-1] / tfs[("h", "throttle")]["den"][-2] > 0.0


def test_h_and_psi_against_the_body_axis_kinematics(capsys: pytest.CaptureFixture) -> None:
    """Independently of the stability-axis model the command uses: from the body-axis decoupled sets,
    ḣ = sin θ0 u + (u0 cos θ0 + w0 sin θ0) θ − cos θ0 w (NED, h = −down, w positive down; ≈ U0 θ − w)
    and ψ̇ = r/cos θ0, so h/δe = ḣ/δe / s and ψ/δr = r/δr / (s cos θ0), at five frequencies."""
    tfs, _ = _tfs(capsys, "navion", "--alt", "10", "--speed", str(U0_MPS), "--tf", "h/elevator",
                  "--tf", "psi/rudder", "--tf", "psi/aileron")  # fmt: skip
    result = trim_straight_level(NAVION, 10.0, U0_MPS)
    body = linearise(NAVION, result, "body")
    lon, lat = body.longitudinal(), body.lateral()
    theta0 = result.theta_rad
    u0, w0 = result.state[3], result.state[5]
    for omega in (0.05, 0.3, 1.0, 3.6, 10.0):
        s = 1j * omega
        u, w, theta = (_response(lon, name, "elevator", s) for name in ("u", "w", "theta"))
        h_dot = (
            math.sin(theta0) * u
            - math.cos(theta0) * w
            + (u0 * math.cos(theta0) + w0 * math.sin(theta0)) * theta
        )
        assert _value(tfs[("h", "elevator")], s) == pytest.approx(h_dot / s, rel=1e-4), omega
        for input_ in ("rudder", "aileron"):
            psi = _response(lat, "r", input_, s) / (s * math.cos(theta0))
            assert _value(tfs[("psi", input_)], s) == pytest.approx(psi, rel=1e-4), (omega, input_)


@pytest.mark.parametrize(
    ("spec", "amplitude", "tolerance"),
    [("h/elevator", 0.002, 0.02), ("h/throttle", 0.05, 0.005), ("psi/rudder", 0.005, 0.001),
     ("psi/aileron", 0.005, 0.005)],
)  # fmt: skip
def test_h_and_psi_step_responses_match_the_nonlinear_simulation(
    capsys: pytest.CaptureFixture, spec: str, amplitude: float, tolerance: float
) -> None:
    """A step on the input held 10 s at 1000 m: the printed transfer function's response (scipy lsim)
    against the nonlinear airframe's (RK4, 0.01 s), max difference over the peak. Measured: h/δe 0.95 %
    (the phugoid's speed change, second order), h/δt 0.09 %, ψ/δr 0.004 %, ψ/δa 0.25 %."""
    output, _, input_ = spec.partition("/")
    tfs, _ = _tfs(capsys, "navion", "--alt", str(SAFE_M), "--speed", str(U0_MPS), "--tf", spec)
    tf = tfs[(output, input_)]
    dt, n = 0.01, 1000
    times = np.arange(n + 1) * dt
    _, linear, _ = signal.lsim(
        signal.TransferFunction(tf["num"], tf["den"]), np.full(n + 1, amplitude), times
    )
    result = trim_straight_level(NAVION, SAFE_M, U0_MPS)
    coords = Coordinates(NAVION, result, "stability")
    c = result.controls
    controls = {"elevator_rad": c.elevator_rad, "aileron_rad": c.aileron_rad, "rudder_rad": c.rudder_rad,
                "throttle": c.throttle}  # fmt: skip
    controls[input_ if input_ == "throttle" else f"{input_}_rad"] += amplitude
    k = 9 if output == "h" else 8  # h, ψ in the linearisation coordinates
    x, z0, nonlinear = result.state, coords.from_state(result.state), [0.0]
    for _ in range(n):
        x = step(NAVION, x, Controls(**controls), dt)
        nonlinear.append(coords.from_state(x)[k] - z0[k])
    peak = np.max(np.abs(nonlinear))
    assert peak > 0.0
    assert np.max(np.abs(linear - np.array(nonlinear))) < tolerance * peak


def test_every_output_of_a_channel_has_a_transfer_function(capsys: pytest.CaptureFixture) -> None:
    """The outputs the bad-output message lists: each longitudinal one over the elevator and each
    lateral one over the rudder has a non-zero numerator (h and ψ were [0])."""
    lon = ("V", "alpha", "q", "theta", "h", "gamma", "h_dot", "n_z")
    lat = ("beta", "p", "r", "phi", "psi", "n_y")
    assert set(lon) | set(lat) == {name for name, _ in OUTPUTS}
    specs = [f"{o}/elevator" for o in lon] + [f"{o}/rudder" for o in lat]
    tfs, _ = _tfs(capsys, "navion", *(a for spec in specs for a in ("--tf", spec)))
    for (output, input_), tf in tfs.items():
        assert np.max(np.abs(tf["num"])) > 0.0, f"{output}/{input_}"
