"""``flightloop trim AIRCRAFT``: trim an aircraft of the library and print the result.

Options are SI: ``--alt`` m, ``--speed`` m/s true airspeed, angles in rad, rates in rad/s, vertical speed
in m/s. ``--json`` prints every figure as ``{"value": ..., "unit": ...}``. A bad option, an unknown
aircraft or an impossible trim ends with a one-line error and exit code 2.
"""

from __future__ import annotations

import argparse
import json
import math

from simulator.aircraft import AircraftModel, load_aircraft
from simulator.flaps import add_flaps_argument, configured, describe, flap_deg
from simulator.trim import (
    FlightCondition,
    TrimResult,
    describe_condition,
    gamma_from_vertical_speed,
    trim,
    trim_on_ground,
    trim_round_earth,
)


def _finite(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be finite, not {text}")
    return value


def add_condition_arguments(parser: argparse.ArgumentParser) -> None:
    """The aircraft and flight-condition options shared by ``trim`` and ``modes`` (SI)."""
    parser.add_argument("aircraft", metavar="AIRCRAFT", help="aircraft from the library (navion, f16, ...)")
    parser.add_argument(
        "--alt",
        type=_finite,
        default=None,
        metavar="M",
        help="geometric altitude above sea level, m (default: the aircraft file's trim)",
    )
    parser.add_argument(
        "--speed",
        type=_finite,
        default=None,
        metavar="MPS",
        help="true airspeed, m/s (default: the aircraft file's trim)",
    )
    climb = parser.add_mutually_exclusive_group()
    climb.add_argument(
        "--gamma",
        type=_finite,
        default=0.0,
        metavar="RAD",
        help="flight-path angle, rad, positive climbing (default 0: level)",
    )
    climb.add_argument(
        "--vertical-speed",
        type=_finite,
        default=None,
        metavar="MPS",
        help="climb (+) or descent (-) rate, m/s, instead of --gamma",
    )
    turn = parser.add_mutually_exclusive_group()
    turn.add_argument(
        "--turn-rate",
        type=_finite,
        default=None,
        metavar="RADPS",
        help="coordinated turn at this rate about the vertical, rad/s (+ right)",
    )
    turn.add_argument(
        "--bank",
        type=_finite,
        default=None,
        metavar="RAD",
        help="coordinated turn at this bank angle, rad (+ right wing down)",
    )
    parser.add_argument(
        "--sideslip",
        type=_finite,
        default=0.0,
        metavar="RAD",
        help="steady-heading sideslip angle beta, rad (+ wind from the right)",
    )
    parser.add_argument(
        "--pitch-rate",
        type=_finite,
        default=0.0,
        metavar="RADPS",
        help="symmetric pull-up at this body pitch rate, rad/s",
    )
    add_flaps_argument(parser)
    parser.add_argument("--json", action="store_true", help="JSON: every figure with its unit")  # fmt: skip


def add_ground_argument(parser: argparse.ArgumentParser) -> None:
    """``--ground`` (at rest on the landing gear) and ``--lat``/``--lon`` (the round Earth)."""
    parser.add_argument(
        "--ground",
        action="store_true",
        help="at rest on the landing gear on the runway (h = 0), engine idle; "
        "the flight-condition options do not apply",
    )
    parser.add_argument(
        "--lat",
        type=_finite,
        default=None,
        metavar="RAD",
        help="trim straight flight on the rotating WGS-84 Earth at this geodetic latitude, rad "
        "(every flight-condition option applies but --bank: give a turn by --turn-rate)",
    )
    parser.add_argument(
        "--lon", type=_finite, default=0.0, metavar="RAD", help="longitude with --lat, rad (default 0)"
    )
    parser.add_argument("--heading", type=_finite, default=0.0, metavar="RAD",
                        help="true heading with --lat, rad (default 0: north)")  # fmt: skip


def model_and_condition(args: argparse.Namespace) -> tuple[AircraftModel, FlightCondition]:
    """The aircraft and the :class:`FlightCondition` the options describe (ValueError if bad)."""
    model = configured(load_aircraft(args.aircraft), args.flaps)
    altitude = model.trim_altitude_m if args.alt is None else args.alt
    speed = model.trim_tas_mps if args.speed is None else args.speed
    gamma = args.gamma
    if args.vertical_speed is not None:
        gamma = gamma_from_vertical_speed(speed, args.vertical_speed)
    condition = FlightCondition(
        altitude_m=altitude, tas_mps=speed, gamma_rad=gamma, turn_rate_radps=args.turn_rate,
        bank_rad=args.bank, sideslip_rad=args.sideslip, pitch_rate_radps=args.pitch_rate,
    )  # fmt: skip
    return model, condition


def figure(value: float, unit: str) -> dict[str, float | str]:
    """One figure of the JSON output."""
    return {"value": value, "unit": unit}


def aircraft_figures(model: AircraftModel) -> dict:
    """The JSON output's aircraft and the flaps it flies at."""
    return {"aircraft": model.key, "flaps": figure(flap_deg(model), "deg")}


def condition_figures(condition: FlightCondition) -> dict:
    """The flight condition as JSON figures."""
    c = condition
    return {
        "kind": c.kind,
        "altitude": figure(c.altitude_m, "m"),
        "tas": figure(c.tas_mps, "m/s"),
        "gamma": figure(c.gamma_rad, "rad"),
        "turn_rate": None if c.turn_rate_radps is None else figure(c.turn_rate_radps, "rad/s"),
        "bank": None if c.bank_rad is None else figure(c.bank_rad, "rad"),
        "sideslip": figure(c.sideslip_rad, "rad"),
        "pitch_rate": figure(c.pitch_rate_radps, "rad/s"),
    }


def trim_rows(result: TrimResult) -> list[tuple[str, float, str]]:
    """(name, value, unit) of every trim figure."""
    c = result.controls
    x = result.state
    return [
        ("alpha", result.alpha_rad, "rad"),
        ("beta", result.beta_rad, "rad"),
        ("phi", result.phi_rad, "rad"),
        ("theta", result.theta_rad, "rad"),
        ("turn_rate", result.turn_rate_radps, "rad/s"),
        ("p", x[10], "rad/s"),
        ("q", x[11], "rad/s"),
        ("r", x[12], "rad/s"),
        ("elevator", c.elevator_rad, "rad"),
        ("aileron", c.aileron_rad, "rad"),
        ("rudder", c.rudder_rad, "rad"),
        ("throttle", c.throttle, "1"),
        ("load_factor", result.load_factor, "g"),
        ("residual_max", result.residual_max, "SI"),
        ("iterations", float(result.iterations), "1"),
    ]


def _condition_line(model: AircraftModel, condition: FlightCondition) -> str:
    return f"{describe(model)} ({model.key}): {describe_condition(condition)}"


def table(rows: list[tuple[str, float, str]]) -> list[str]:
    """Aligned ``name  value  unit`` lines, with degrees beside radians."""
    lines = []
    for name, value, unit in rows:
        extra = f"  ({math.degrees(value):9.4f} deg)" if unit == "rad" else ""
        if unit == "rad/s":
            extra = f"  ({math.degrees(value):9.4f} deg/s)"
        lines.append(f"  {name:<14s}{value:>14.6g}  {unit:<6s}{extra}")
    return lines


def _round_earth(model: AircraftModel, condition: FlightCondition, args: argparse.Namespace) -> int:
    r = trim_round_earth(
        model, args.lat, args.lon, condition.altitude_m, condition.tas_mps, args.heading, condition.gamma_rad,
        condition.turn_rate_radps or 0.0, condition.sideslip_rad, condition.pitch_rate_radps,
    )  # fmt: skip
    c = r.controls
    rows = [("alpha", r.alpha_rad, "rad"), ("phi", r.phi_rad, "rad"), ("theta", r.theta_rad, "rad"),
            ("elevator", c.elevator_rad, "rad"), ("aileron", c.aileron_rad, "rad"),
            ("rudder", c.rudder_rad, "rad"), ("throttle", c.throttle, "1"),
            ("load_factor", r.load_factor, "g"), ("residual_max", r.residual_max, "SI"),
            ("iterations", float(r.iterations), "1")]  # fmt: skip
    place = {
        "lat": figure(args.lat, "rad"),
        "lon": figure(args.lon, "rad"),
        "heading": figure(args.heading, "rad"),
    }
    if args.json:
        figures = {name: figure(value, unit) for name, value, unit in rows}
        print(json.dumps({**aircraft_figures(model),
                          "condition": {**condition_figures(condition), **place, "earth": "WGS-84 rotating"},
                          "trim": figures}, indent=2))  # fmt: skip
    else:
        print(_condition_line(model, condition) + f", round rotating Earth at lat {args.lat:g} rad, "
              f"lon {args.lon:g} rad, heading {args.heading:g} rad")  # fmt: skip
        print("\n".join(table(rows)))
    return 0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``flightloop trim``."""
    parser.description = (
        "Trim an aircraft of the library: straight and level, climb or descent, coordinated turn, "
        "steady-heading sideslip, symmetric pull-up, or at rest on the ground. Options are SI: m, m/s (true "
        "airspeed), rad, rad/s."
    )
    add_condition_arguments(parser)
    add_ground_argument(parser)


FLIGHT_OPTIONS = {
    "alt": None, "speed": None, "gamma": 0.0, "vertical_speed": None, "turn_rate": None, "bank": None,
    "sideslip": 0.0, "pitch_rate": 0.0, "lat": None,
}  # fmt: skip
"""The flight-condition options and their defaults: ``--ground`` refuses any other value."""


def run(args: argparse.Namespace) -> int:
    """Trim and print a table (or JSON with ``--json``); errors are ValueErrors (one line, exit 2)."""
    if args.ground:
        given = [f"--{k.replace('_', '-')}" for k, v in FLIGHT_OPTIONS.items() if getattr(args, k) != v]
        if given:
            raise ValueError(f"--ground trims the aircraft at rest: {', '.join(given)} does not apply")
        model = configured(load_aircraft(args.aircraft), args.flaps)
        result = trim_on_ground(model)
        rows = [("height_cg", -result.state[2], "m"), ("phi", result.phi_rad, "rad"),
                ("theta", result.theta_rad, "rad"), ("gear_load", result.load_factor, "g"),
                ("residual_max", result.residual_max, "SI"),
                ("iterations", float(result.iterations), "1")]  # fmt: skip
        if args.json:
            figures = {name: figure(value, unit) for name, value, unit in rows}
            print(
                json.dumps(
                    {
                        **aircraft_figures(model),
                        "condition": {"kind": "ground"},
                        "trim": figures,
                    },
                    indent=2,
                )
            )
        else:
            print(f"{describe(model)} ({model.key}), at rest on the ground (runway h = 0 m), engine idle")
            print("\n".join(table(rows)))
        return 0
    model, condition = model_and_condition(args)
    if args.lat is not None:
        if condition.bank_rad is not None:
            raise ValueError("--lat trims a turn by its --turn-rate, not --bank")
        return _round_earth(model, condition, args)
    result = trim(model, condition)
    if args.json:
        print(json.dumps({
            **aircraft_figures(model),
            "condition": condition_figures(condition),
            "trim": {name: figure(value, unit) for name, value, unit in trim_rows(result)},
        }, indent=2))  # fmt: skip
    else:
        print(_condition_line(model, condition))
        print("\n".join(table(trim_rows(result))))
    return 0
