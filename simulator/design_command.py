"""``flightloop design AIRCRAFT``: design our autopilot from the aircraft's linearisation and print the
gains at each design point and every loop's crossover, gain and phase margin.

``--alt`` (m) and ``--speed`` (m/s true airspeed) move the design: points at 0.8, 1.0 and 1.25 times the
speed at that altitude (:mod:`simulator.autopilot.design`); the other flight-condition options of
``flightloop trim`` are refused (the design trims straight and level flight). ``--json`` prints every
figure as ``{"value": ..., "unit": ...}``.

``--law lqr`` prints the LQR stability augmentation's designs instead (:func:`simulator.autopilot.lqr.
design_report`: gain matrices, open- and closed-loop modes, loop-at-input margins as designed and as
implemented at ``--dt``), ``--law ndi`` the dynamic inversion's (bandwidths, control effectiveness);
their ``--json`` is the report itself, SI with the unit in every key's name.
"""

from __future__ import annotations

import argparse
import json
import math

from simulator.aircraft import AircraftModel
from simulator.autopilot.design import (
    GAIN_UNITS,
    GM_REQUIRED_DB,
    LOOPS,
    PM_REQUIRED_DEG,
    Design,
    design,
)
from simulator.flaps import describe
from simulator.trim import FlightCondition, trim
from simulator.trim_command import add_condition_arguments, figure, model_and_condition


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``flightloop design``."""
    parser.description = (
        "Design the flightloop autopilot from an aircraft's own linearisation (root locus for the dampers, "
        "crossover frequencies for the other loops, scheduled over dynamic pressure) and print the gains "
        "and every loop's crossover, gain and phase margin. Options are SI: m, m/s (true airspeed)."
    )
    add_condition_arguments(parser)
    parser.add_argument(
        "--law",
        choices=("flightloop", "lqr", "ndi"),
        default="flightloop",
        help="which of our laws to design (default: flightloop, the classical loops)",
    )
    parser.add_argument("--dt", type=_loop_step, default=0.002, metavar="S",
                        help="loop step of the lqr and ndi margins, s, 0-0.1 (default 0.002)")  # fmt: skip


def _loop_step(text: str) -> float:
    """``--dt``: a loop step in (0, 0.1] s, whichever law is designed (a bad option is refused even where
    the law does not use it)."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and 0.0 < value <= 0.1):
        raise argparse.ArgumentTypeError(f"must be a loop step in (0, 0.1] s, got {text!r}")
    return value


def _json_number(value: float) -> float | str:
    """JSON has no inf/NaN: those are written as strings."""
    return value if math.isfinite(value) else str(value)


def _as_json(result: Design, name: str) -> dict:
    return {
        "aircraft": result.aircraft,
        "name": name,
        "requirements": {
            "gain_margin": figure(GM_REQUIRED_DB, "dB"),
            "phase_margin": figure(PM_REQUIRED_DEG, "deg"),
        },
        "stable": result.stable,
        "ok": result.ok,
        "points": [
            {
                "altitude": figure(p.altitude_m, "m"),
                "tas": figure(p.tas_mps, "m/s"),
                "cas": figure(p.cas_mps, "m/s"),
                "qbar": figure(p.qbar_pa, "Pa"),
                "gains": {k: figure(v, GAIN_UNITS[k]) for k, v in p.gains.items()},
                "targets": {
                    k: figure(v, "rad/s" if k.endswith("_radps") else "1") for k, v in p.targets.items()
                },
            }
            for p in result.points
        ],
        "loops": [
            {
                "name": loop.name,
                "broken_at": LOOPS[loop.name],
                "crossover": {"value": _json_number(loop.margins.crossover_radps), "unit": "rad/s"},
                "gain_margin": {"value": _json_number(loop.margins.gain_margin_db), "unit": "dB"},
                "phase_margin": {"value": _json_number(loop.margins.phase_margin_deg), "unit": "deg"},
                "ok": loop.margins.ok,
                "worst_case": loop.configuration,
            }
            for loop in result.loops
        ],
    }


def run(args: argparse.Namespace) -> int:
    """Design, print; errors are ValueErrors (one line, exit 2)."""
    model, condition = model_and_condition(args)
    if condition.kind != "level":
        raise ValueError(
            f"design trims straight and level flight: --alt and --speed only, not a {condition.kind}"
        )
    if args.law != "flightloop":
        return _print_report(model, condition, args)
    result = design(model, condition.altitude_m, condition.tas_mps)
    if args.json:
        print(json.dumps(_as_json(result, model.name), indent=1))
        return 0
    points = result.points
    print(
        f"{describe(model)} ({model.key}): flightloop autopilot designed at {len(points)} trims, "
        f"h {points[0].altitude_m:g} m; closed loops {'stable' if result.stable else 'NOT STABLE'}"
    )
    print(
        f"\nGains (scheduled over qbar){'':22s}"
        + "".join(f"{p.tas_mps:>10.1f}" for p in points)
        + "  TAS m/s"
    )
    print(f"  {'':47s}" + "".join(f"{p.qbar_pa:>10.0f}" for p in points) + "  qbar Pa")
    for name, unit in GAIN_UNITS.items():
        print(f"  {name:<10s} {unit:<36s}" + "".join(f"{p.gains[name]:>10.4g}" for p in points))
    print(
        f"\nLoops: worst case over the configurations and points (GM >= {GM_REQUIRED_DB:g} dB, "
        f"PM >= {PM_REQUIRED_DEG:g} deg)"
    )
    print(f"  {'loop':<16s}{'broken at':<15s}{'wc rad/s':>9s}{'GM dB':>8s}{'PM deg':>8s}  ok  worst case")
    for loop in result.loops:
        m = loop.margins
        print(
            f"  {loop.name:<16s}{LOOPS[loop.name]:<15s}{m.crossover_radps:>9.3f}{m.gain_margin_db:>8.1f}"
            f"{m.phase_margin_deg:>8.1f}  {'yes' if m.ok else 'NO '} {loop.configuration}"
        )
    return 0


def _margin_text(margin: dict) -> str:
    def db(value: float | None) -> str:
        return "inf" if value is None else f"{value:.1f}"

    phase = "none" if margin["phase_deg"] is None else f"{margin['phase_deg']:.1f} deg"
    return (
        f"{margin['input']} -{db(margin['gain_reduction_db'])}/+{db(margin['gain_increase_db'])} dB {phase}"
    )


def _print_report(model: AircraftModel, condition: FlightCondition, args: argparse.Namespace) -> int:
    """``--law lqr|ndi``: the law's design report, as a table or as JSON."""
    from simulator.autopilot import lqr, ndi

    law = {"lqr": lqr, "ndi": ndi}[args.law]
    report = law.design_report(model, trim(model, condition), args.dt)
    if args.json:
        print(json.dumps(report, indent=1))
        return 0
    print(
        f"{describe(model)} ({model.key}): {args.law} law designed from its linearisation, "
        f"loop step {args.dt:g} s"
    )
    if args.law == "ndi":
        for name, value in report["bandwidths_radps"].items():
            print(f"  {name:<32s}{value:>10.3g} rad/s")
        print("  control effectiveness (p, q, r dot per elevator, aileron, rudder), rad/s^2 per rad:")
        for axis, row in zip("pqr", report["effectiveness_radps2_per_rad"], strict=True):
            print(f"    {axis}_dot  " + "".join(f"{v:>10.3f}" for v in row))
        return 0
    for point in report["schedule"]:
        print(f"\nTAS {point['tas_mps']:.1f} m/s, qbar {point['qbar_pa']:.0f} Pa")
        for name, d in point["designs"].items():
            modes = ", ".join(
                f"{m['name'] or 'mode'} wn {m['natural_frequency_radps']:.2f} z {m['damping_ratio']:.2f}"
                if m["damping_ratio"] < 1.0
                else f"{m['name'] or 'mode'} {m['eigenvalue'][0]:.2f}"
                for m in d["closed_loop"]
            )
            states = ", ".join(d["states"] + [f"int {i}" for i in d["integrals"]])
            print(f"  {name}: states {states} -> inputs {', '.join(d['inputs'])}")
            for row_name, row in zip(d["inputs"], d["gain"], strict=True):
                print(f"    K {row_name:<10s}" + "".join(f"{v:>10.4g}" for v in row))
            print(f"    closed loop: {modes}")
            print(
                "    margins as implemented: " + "; ".join(_margin_text(m) for m in d["margins_implemented"])
            )
    return 0
