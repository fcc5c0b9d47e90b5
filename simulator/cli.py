"""flightloop: a real-time, pilot-in-the-loop flight simulator (the ``flightloop`` command line).

``flightloop fly``      fly (sim here; viewer, cockpit and recorder as child processes)
``flightloop run``      fly a scenario file headless (``fly --headless --scenario``)
``flightloop view``     the browser 3D view and cockpit page of a run
``flightloop record``   the MCAP recorder node alone
``flightloop replay``   publish a recorded run on the bus
``flightloop log``      inspect, export and recover recordings
``flightloop trim``     trim an aircraft; ``flightloop modes``: linearise, modes, transfer functions
``flightloop platform`` the motion-platform driver node
``flightloop design``   design our autopilots from the linearisation (``--law flightloop|lqr|ndi``)
``flightloop hq``       handling-qualities criteria at a trim, with charts (``--plot DIR``)
``flightloop cueing``   motion-cueing experiments (``cueing compare``, ``cueing tune``)

Options are SI (m, m/s, Hz, s). A bad option or input ends with a one-line error and exit code 2,
never a traceback (set FLIGHTLOOP_DEBUG=1 to see one).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from collections.abc import Callable, Sequence
from typing import NoReturn

from simulator.bus import DEFAULT_ENDPOINT, DEFAULT_RUN, BusError, check_run_name
from simulator.control_delay import MAX_CONTROL_DELAY_S
from simulator.flaps import add_flaps_argument
from simulator.loop import MAX_RATE_HZ, MIN_RATE_HZ, tick_period_ns
from simulator.variable_stability import MAX_SP_DAMPING_SCALE
from simulator.wind import MAX_STEADY_WIND_MPS


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line: ``flightloop fly: error: ... (see --help)``."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _positive_seconds(text: str) -> float:
    value = float(text)
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a positive number of seconds, not {text}")
    return value


def _from_zero_to(high: float, unit: str = "") -> Callable[[str], float]:
    """An argparse type: a number within 0..``high`` (its ``unit`` named in the error)."""

    def parse(text: str) -> float:
        value = float(text)
        if not (math.isfinite(value) and 0.0 <= value <= high):
            raise argparse.ArgumentTypeError(f"must be 0-{high:g}{unit}, not {text}")
        return value

    parse.__name__ = "number"  # argparse's "invalid number value" for text that is not one
    return parse


def _rate(text: str) -> float:
    try:
        value = float(text)
        tick_period_ns(value)
    except ValueError as error:
        reason = str(error) if "outside" in str(error) else f"not a rate: {text}"
        raise argparse.ArgumentTypeError(reason) from None
    return value


def _port(text: str) -> int:
    value = int(text)
    if not 0 < value < 65536:
        raise argparse.ArgumentTypeError(f"port {value} is outside 1-65535")
    return value


def _run_name(text: str) -> str:
    try:
        return check_run_name(text)
    except BusError as error:
        raise argparse.ArgumentTypeError(str(error)) from None


def _finite(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be finite, not {text}")
    return value


def _add_degradation_arguments(parser: argparse.ArgumentParser) -> None:
    """The handling-qualities degradations a run can fly (a scenario's are overridden by them)."""
    parser.add_argument(
        "--control-delay",
        type=_from_zero_to(MAX_CONTROL_DELAY_S, " s"),
        default=None,
        metavar="S",
        help="added time delay of the pilot's controls, s (a handling-qualities degradation; default 0, "
        "or the scenario's)",
    )
    parser.add_argument(
        "--sp-damping-scale",
        type=_from_zero_to(MAX_SP_DAMPING_SCALE),
        default=None,
        metavar="X",
        help="short-period damping ratio times X at its frequency, by alpha and q fed back to the "
        "elevator (a variable-stability aircraft; default 1, or the scenario's)",
    )


def _add_bus_arguments(parser: argparse.ArgumentParser) -> None:
    bus = parser.add_argument_group("bus")
    bus.add_argument(
        "--bus",
        default=DEFAULT_ENDPOINT,
        metavar="ENDPOINT",
        help=f"Zenoh endpoint the nodes meet on (default {DEFAULT_ENDPOINT}, loopback only)",
    )
    bus.add_argument(
        "--run",
        default=DEFAULT_RUN,
        type=_run_name,
        help=f"run name: topics are flightloop/<run>/... (default {DEFAULT_RUN})",
    )


def _wind(text: str) -> tuple[float, float, float]:
    parts = text.split(",")
    try:
        values = tuple(float(part) for part in parts)
    except ValueError:
        values = ()
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(f"wind must be three finite numbers N,E,D in m/s, got {text!r}")
    if math.hypot(*values) > MAX_STEADY_WIND_MPS:
        raise argparse.ArgumentTypeError(
            f"wind {text} is {math.hypot(*values):g} m/s; at most {MAX_STEADY_WIND_MPS:g} m/s"
        )
    return values  # type: ignore[return-value]


SCENARIO_FIXES = (
    "aircraft",
    "rate",
    "altitude",
    "speed",
    "wind",
    "turbulence",
    "integrator",
    "pilot",
    "cueing",
    "platform",
    "flaps",
)
"""``fly`` options a scenario sets: given with ``--scenario`` they are an error (``--fast``, ``--duration``,
``--seed``, ``--control-delay`` and ``--sp-damping-scale`` override the scenario's)."""


def _add_fly(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser(
        "fly",
        help="fly an aircraft (sim + browser view + optional MCAP recorder)",
        description="Fly a trimmed aircraft. Options are SI: m, m/s, Hz, s.",
    )
    parser.add_argument(
        "--aircraft", default="navion", help="aircraft from the library: navion (default), c172, f16"
    )
    parser.add_argument(
        "--rate",
        type=_rate,
        default=500.0,
        help=f"loop rate in Hz, {MIN_RATE_HZ:g}-{MAX_RATE_HZ:g} (default 500)",
    )
    parser.add_argument(
        "--duration", type=_positive_seconds, default=None, help="sim seconds to fly (default: until Ctrl-C)"
    )
    parser.add_argument("--headless", action="store_true", help="no browser view")
    parser.add_argument("--fast", action="store_true", help="as fast as possible instead of real time")
    parser.add_argument("--record", metavar="PATH", help="record every bus message of the run to this MCAP")
    parser.add_argument(
        "--seed", type=int, default=None, help="seed of every random source (default 0, or the scenario's)"
    )
    parser.add_argument(
        "--altitude",
        type=_finite,
        default=None,
        metavar="M",
        help="trim altitude above sea level, m (default: the aircraft's)",
    )
    parser.add_argument(
        "--speed",
        type=_finite,
        default=None,
        metavar="MPS",
        help="trim true airspeed, m/s (default: the aircraft's)",
    )
    add_flaps_argument(parser)
    parser.add_argument(
        "--wind",
        type=_wind,
        default=(0.0, 0.0, 0.0),
        metavar="N,E,D",
        help="steady wind, the air's velocity (north, east, down), m/s (default 0,0,0); "
        "write --wind=-5,0,0 when it starts with a minus",
    )
    parser.add_argument(
        "--turbulence",
        choices=("none", "light", "moderate", "severe"),
        default="none",
        help="Dryden turbulence per MIL-F-8785C, seeded by --seed (default none)",
    )
    parser.add_argument(
        "--integrator",
        choices=("rk4", "ab2"),
        default="rk4",
        help="airframe integrator: rk4 (default), or ab2, one rate evaluation a step as JSBSim's "
        "(simulator/integrators.py; flat Earth, RK4 near the ground)",
    )
    parser.add_argument(
        "--pilot",
        default=None,
        metavar="SCRIPT",
        help="pilot script flying the run: a TOML path or a shipped name (simulator/data/scripts/), "
        "e.g. 3-2-1-1, pitch-hold; a human on the bus overrides it beyond 5%% stick",
    )
    parser.add_argument(
        "--cueing",
        choices=("none", "classical", "optimal", "mpc", "neutral"),
        default="none",
        help="motion-cueing algorithm driving the motion platform (topic platform; default none: no "
        "platform); switch live with the run-control command cueing",
    )
    parser.add_argument(
        "--platform", default="moog", help="motion platform preset (default moog: a Moog 6DOF2000E-class)"
    )
    _add_degradation_arguments(parser)
    parser.add_argument(
        "--wait-for",
        default="",
        metavar="NODES",
        help="comma-separated names of other nodes of the run to wait for before flying",
    )
    parser.add_argument("--host", default="127.0.0.1", help="viewer address (default 127.0.0.1)")
    parser.add_argument("--port", type=_port, default=8080, help="viewer port (default 8080)")
    parser.add_argument(
        "--scenario",
        default=None,
        metavar="FILE",
        help="fly a scenario (a TOML path or a shipped name, simulator/data/scenarios/); it sets the "
        "aircraft, start, wind, pilot, ...; --fast, --duration, --seed and the degradations override it",
    )
    _add_bus_arguments(parser)
    parser.set_defaults(func=_run_fly)
    parser.set_defaults(flight_defaults={name: parser.get_default(name) for name in SCENARIO_FIXES})


def _add_run(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser(
        "run",
        help="fly a scenario headless (what fly --headless --scenario does)",
        description="Fly a scenario file headless: `flightloop fly --headless --scenario SCENARIO`. "
        "Options are SI: s.",
    )
    parser.add_argument("scenario", metavar="SCENARIO", help="scenario TOML path or shipped name")
    parser.add_argument(
        "--fast", action="store_true", help="as fast as possible (default: the scenario's mode)"
    )
    parser.add_argument("--record", metavar="PATH", help="record every bus message of the run to this MCAP")
    parser.add_argument(
        "--duration",
        type=_positive_seconds,
        default=None,
        help="sim seconds to fly (default: the scenario's)",
    )
    parser.add_argument(
        "--seed", type=int, default=None, help="seed of every random source (default: the scenario's)"
    )
    parser.add_argument(
        "--pilot",
        default=None,
        metavar="SCRIPT",
        help="pilot script flying a scenario that names none: a TOML path or a shipped name",
    )
    _add_degradation_arguments(parser)
    _add_bus_arguments(parser)
    parser.set_defaults(func=_run_scenario)


def _run_scenario(args: argparse.Namespace) -> int:
    """``run``: the ``fly`` command line of a headless scenario flight, then fly it."""
    fly_args = ["fly", "--headless", "--scenario", args.scenario, "--bus", args.bus, "--run", args.run]
    fly_args += ["--fast"] * args.fast + ["--record", args.record] * bool(args.record)
    fly_args += ["--duration", repr(args.duration)] * (args.duration is not None)
    fly_args += ["--seed", str(args.seed)] * (args.seed is not None)
    fly_args += ["--pilot", args.pilot] * (args.pilot is not None)
    fly_args += ["--control-delay", repr(args.control_delay)] * (args.control_delay is not None)
    fly_args += ["--sp-damping-scale", repr(args.sp_damping_scale)] * (args.sp_damping_scale is not None)
    fly_parsed = build_parser("fly").parse_args(fly_args)
    return fly_parsed.func(fly_parsed)


def _run_fly(args: argparse.Namespace) -> int:
    from simulator.fly import fly

    return fly(args)


NODES = {
    "view": ("web.viewer", "the browser 3D view and readouts of a run (viser)"),
    "record": ("recordings.recorder", "record every bus message of a run to MCAP"),
    "replay": ("recordings.replay", "publish a recorded run on the bus, with its timing, pause and seek"),
    "platform": ("simulator.platform_node", "motion-platform driver: commands to UDP, simulated servos"),
}
"""Node commands: module (providing ``add_arguments(parser)`` and ``run(args) -> int``) and help."""

TOOLS = {
    "log": ("recordings.log_command", "inspect, export (CSV) and recover MCAP logs"),
    "trim": ("simulator.trim_command", "trim an aircraft (level, climb, turn, sideslip, pull-up, ground)"),
    "modes": ("simulator.modes_command", "linearise about a trim: modes, derivatives, transfer functions"),
    "design": ("simulator.design_command", "design the autopilot from the linearisation: gains and margins"),
    "cueing": ("simulator.cueing_command", "motion cueing: compare and tune washout algorithms"),
    "hq": ("simulator.hq_command", "handling qualities at a trim: Neal–Smith, bandwidth, Smith–Geddes"),
}
"""Commands that are not nodes (no bus options); same module convention as NODES."""


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The ``flightloop`` argument parser; only the node module of ``command`` is imported."""
    import importlib

    parser = _Parser(prog="flightloop", description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    _add_fly(sub)
    _add_run(sub)
    for name, (module, help_text) in {**NODES, **TOOLS}.items():
        node_parser = sub.add_parser(name, help=help_text, description=help_text)
        if name == command:
            node = importlib.import_module(module)
            node.add_arguments(node_parser)
            if name in NODES:
                _add_bus_arguments(node_parser)
            node_parser.set_defaults(func=node.run)
    return parser


def _user_errors() -> tuple[type[BaseException], ...]:
    from simulator.fly import FlyError

    return (BusError, FlyError, ValueError, OSError)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``flightloop`` console script; returns the exit code."""
    sys.stdout.reconfigure(line_buffering=True)  # progress lines reach pipes and logs at once
    argv = list(sys.argv[1:] if argv is None else argv)
    command = next((word for word in argv if not word.startswith("-")), None)
    args = build_parser(command).parse_args(argv)
    func: Callable[[argparse.Namespace], int] = args.func
    try:
        return func(args)
    except BrokenPipeError:  # the reader went away (``| head``): stop quietly, as a SIGPIPE'd tool does
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # no second error at exit's flush
        return 141
    except _user_errors() as error:
        if os.environ.get("FLIGHTLOOP_DEBUG"):
            raise
        print(f"flightloop: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
