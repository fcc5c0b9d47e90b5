"""``flightloop modes AIRCRAFT``: trim, linearise and print the modes, derivatives and transfer functions.

The flight-condition options are those of ``flightloop trim`` (SI: m, m/s true airspeed, rad, rad/s).
Prints the named modes of the full linear model (stability axes, with the model's own states) beside
those of the decoupled longitudinal and lateral sets and the textbook approximations, the dimensional
and nondimensional stability derivatives, and transfer functions (``--tf OUTPUT/INPUT``, repeatable;
by default θ/δe, q/δe, n_z/δe, φ/δa, β/δr of the decoupled sets). ``--json`` prints all of it with
units, A, B, C, D included.

A transfer function is taken from the decoupled set of its input: longitudinal (V, α, q, θ + own states)
for elevator and throttle, lateral-directional (β, p_s, r_s, φ + own states) for aileron and rudder. The
height h and the heading ψ are states of neither set: h/δ and ψ/δ are the integrals of the set's
linearised ḣ and ψ̇ (the rows of the full A and B for h and ψ, on the set's states and inputs), so they
have the set's denominator times a free integrator s, e.g. h/δe = (ḣ/δe)/s; at level trim
ḣ = V (θ − α) ≈ U0 θ − w (body w, NED: h = −down) and ψ̇ = r/cos θ0 (body r). As for the other states
of the decoupled sets, h feeds nothing back (the density gradient, which the full model's height mode
carries, is left out).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math

import numpy as np

from simulator.flaps import describe
from simulator.linearise import LinearModel, linearise, stability_derivatives
from simulator.modes import Mode, approximations, modes
from simulator.trim import trim
from simulator.trim_command import (
    add_condition_arguments,
    aircraft_figures,
    condition_figures,
    figure,
    model_and_condition,
)

DEFAULT_TFS = ("theta/elevator", "q/elevator", "n_z/elevator", "phi/aileron", "beta/rudder")
_LATERAL_INPUTS = ("aileron", "rudder")
_INTEGRATED = ("h", "psi")
"""Outputs that are states of the full model but of neither decoupled set: integrals of their rates."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``flightloop modes``."""
    parser.description = (
        "Trim an aircraft, linearise it about the trim and print its modes, stability derivatives and "
        "transfer functions. Options are SI: m, m/s (true airspeed), rad, rad/s."
    )
    add_condition_arguments(parser)
    parser.add_argument(
        "--tf",
        action="append",
        metavar="OUTPUT/INPUT",
        help="transfer function to print, e.g. theta/elevator (repeatable; default: "
        + ", ".join(DEFAULT_TFS) + ")",
    )  # fmt: skip


def _mode_json(m: Mode) -> dict:
    return {
        "name": m.name,
        "eigenvalue": {"real": m.eigenvalue.real, "imag": m.eigenvalue.imag, "unit": "1/s"},
        "natural_frequency": figure(m.natural_frequency_radps, "rad/s"),
        "damping_ratio": figure(m.damping_ratio, "1"),
        "period": None if m.period_s is None else figure(m.period_s, "s"),
        "time_to_half": None if m.time_to_half_s is None else figure(m.time_to_half_s, "s"),
        "time_to_double": None if m.time_to_double_s is None else figure(m.time_to_double_s, "s"),
        "shape": {
            k: {"magnitude": abs(v), "phase_rad": math.atan2(v.imag, v.real)} for k, v in m.shape.items()
        },
    }


def _mode_line(m: Mode) -> str:
    lam = m.eigenvalue
    value = f"{lam.real:+.5g}" + (f" ± {abs(lam.imag):.5g}j" if m.oscillatory else "")
    period = f"{m.period_s:8.3f}" if m.period_s is not None else "       -"
    if m.time_to_half_s is not None:
        time = f"t½ {m.time_to_half_s:9.3f}"
    elif m.time_to_double_s is not None:
        time = f"t2 {m.time_to_double_s:9.3f}"
    else:
        time = "   neutral  "
    return (
        f"  {m.name:<30s}{value:>26s}  {m.natural_frequency_radps:9.4f}  {m.damping_ratio:7.4f}  "
        f"{period}  {time}"
    )


_MODE_HEADER = f"  {'mode':<30s}{'eigenvalue 1/s':>26s}  {'wn rad/s':>9s}  {'zeta':>7s}  {'T s':>8s}  time s"


def _submodel(lin: LinearModel, input_: str) -> LinearModel:
    return lin.lateral() if input_ in _LATERAL_INPUTS else lin.longitudinal()


def _rate_model(lin: LinearModel, sub: LinearModel, state: str) -> LinearModel:
    """``sub`` with its output ``state`` (h or ψ) replaced by that state's rate: the full model's row of
    A and B for it, on ``sub``'s states and inputs (the linearised ḣ or ψ̇ of the decoupled set)."""
    k = lin.states.index(state)
    i = sub.outputs.index(state)
    c, d = sub.c.copy(), sub.d.copy()
    c[i] = lin.a[k, [lin.states.index(s) for s in sub.states]]
    d[i] = lin.b[k, [lin.inputs.index(s) for s in sub.inputs]]
    return dataclasses.replace(sub, c=c, d=d)


def _transfer(lin: LinearModel, spec: str) -> tuple[str, str, list[float], list[float], str]:
    output, sep, input_ = spec.partition("/")
    if not sep:
        raise ValueError(f"--tf {spec!r}: expected OUTPUT/INPUT, e.g. theta/elevator")
    sub = _submodel(lin, input_)
    if output in _INTEGRATED:  # h, ψ: the integral of their rate, the set's denominator times s
        rate = _rate_model(lin, sub, output).transfer_function(output, input_)
        num, den = rate.num, np.append(rate.den, 0.0)
    else:
        tf = sub.transfer_function(output, input_)
        num, den = tf.num, tf.den
    unit = f"{lin.output_units[lin.outputs.index(output)]}/{lin.input_units[lin.inputs.index(input_)]}"
    return output, input_, [float(v) for v in num], [float(v) for v in den], unit


def run(args: argparse.Namespace) -> int:
    """Trim, linearise, print; errors are ValueErrors (one line, exit 2)."""
    model, condition = model_and_condition(args)
    result = trim(model, condition)
    lin = linearise(model, result, "stability")
    full, lon, lat = modes(lin), modes(lin.longitudinal()), modes(lin.lateral())
    approx = approximations(lin)
    derivs = stability_derivatives(model, result)
    tfs = [_transfer(lin, spec) for spec in (args.tf or DEFAULT_TFS)]
    if args.json:
        print(json.dumps({
            **aircraft_figures(model),
            "condition": condition_figures(condition),
            "trim": {"alpha": figure(result.alpha_rad, "rad"), "theta": figure(result.theta_rad, "rad"),
                     "elevator": figure(result.controls.elevator_rad, "rad"),
                     "throttle": figure(result.controls.throttle, "1")},
            "modes": [_mode_json(m) for m in full],
            "longitudinal_modes": [_mode_json(m) for m in lon],
            "lateral_modes": [_mode_json(m) for m in lat],
            "approximations": [_mode_json(m) for m in approx.values()],
            "derivatives": {d.name: {"value": d.value, "unit": d.unit, "nondimensional": d.nd_name,
                                     "nondimensional_value": d.nd_value} for d in derivs.values()},
            "transfer_functions": [{"output": o, "input": i, "num": n, "den": d, "unit": u, "s_unit": "1/s"}
                                   for o, i, n, d, u in tfs],
            "linear_model": {
                "axes": lin.axes,
                "states": _named(lin.states, lin.state_units),
                "inputs": _named(lin.inputs, lin.input_units),
                "outputs": _named(lin.outputs, lin.output_units),
                "A": lin.a.tolist(), "B": lin.b.tolist(), "C": lin.c.tolist(), "D": lin.d.tolist(),
            },
        }, indent=1))  # fmt: skip
        return 0
    print(
        f"{describe(model)} ({model.key}), {condition.kind}: h {condition.altitude_m:g} m, "
        f"TAS {condition.tas_mps:g} m/s; trim alpha {result.alpha_rad:.5f} rad, "
        f"elevator {result.controls.elevator_rad:.5f} rad, throttle {result.controls.throttle:.4f}"
    )
    for title, group in (
        ("Modes, full linear model (stability axes)", full),
        ("Longitudinal set (V, alpha, q, theta + own states)", lon),
        ("Lateral-directional set (beta, p_s, r_s, phi + own states)", lat),
        ("Approximations", list(approx.values())),
    ):
        print(f"\n{title}\n{_MODE_HEADER}")
        print("\n".join(_mode_line(m) for m in group))
    print("\nStability derivatives (stability axes; force/mass, moment/inertia; the symmetric-flight set)")
    for d in (d for d in derivs.values() if _symmetric(d.name)):
        print(f"  {d.name:<7s}{d.value:>14.6g}  {d.unit:<12s}  {d.nd_name:<16s}{d.nd_value:>12.6g}")
    print("\nTransfer functions (s in 1/s)")
    for output, input_, num, den, unit in tfs:
        print(f"  {output}/{input_} [{unit}]: num {_poly(num)}; den {_poly(den)}")
    return 0


def _named(names: tuple[str, ...], units: tuple[str, ...]) -> list[dict[str, str]]:
    return [{"name": n, "unit": u} for n, u in zip(names, units, strict=True)]


def _symmetric(name: str) -> bool:
    """True for the derivatives that are not zero by symmetry in symmetric flight (X, Z, M in u, w, q,
    δe, δt; Y, L, N in v, p, r, δa, δr; and Mẇ)."""
    axis, variable = name[0], name[1:]
    return name == "Mwdot" or (variable in ("u", "w", "q", "de", "dt")) == (axis in "XZM")


def _poly(coefficients: list[float]) -> str:
    return "[" + ", ".join(f"{c:.6g}" for c in coefficients) + "]"
