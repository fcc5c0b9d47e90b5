"""``flightloop fly``: the sim in this process, the viewer and the recorder as child processes.

Order of a flight: load and trim the aircraft, or load a scenario and solve its start (errors end
here, before anything starts), open the bus, start the recorder (``--record``) and the viewer (unless
``--headless``), wait until both have joined the run, fly, publish the run's end, let the recorder
finish its file, stop the viewer. While it flies, each of the run's Events (a touchdown, an autopilot
engagement, a crash, ...) is a line on the console, with its sim time.

The children run in their own process group, so a Ctrl-C at the terminal reaches only this process,
which then stops them in order (the recorder closes its file after the last message). They are also
told by the kernel to stop if this process dies (Linux ``PR_SET_PDEATHSIG``). A child that dies
mid-flight is reported and the flight goes on.
"""

from __future__ import annotations

import argparse
import ctypes
import queue
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path

import msgspec
import zenoh

from simulator import messages
from simulator.bus import check_can_listen, key, open_session, wait_for_nodes
from simulator.sim_node import RunSummary, SimConfig, SimNode

JOIN_TIMEOUT_S = 30.0
RECORDER_FINISH_TIMEOUT_S = 30.0
CHILD_STOP_TIMEOUT_S = 5.0


class FlyError(Exception):
    """A flight could not start (bad option, unwritable path, a node that did not come up)."""


def check_record_path(path: str) -> Path:
    """Return ``path`` if an MCAP file can be written there, else raise FlyError saying why: the file is
    opened for appending (created, then removed again, where it was not there), so whatever the file
    system says (permissions, a read-only or virtual file system such as /proc, root or not) is the
    answer, before any node starts."""
    target = Path(path)
    if target.is_dir():
        raise FlyError(f"cannot record to {path}: it is a directory")
    parent = target.parent if str(target.parent) else Path(".")
    if not parent.is_dir():
        raise FlyError(f"cannot record to {path}: directory {parent} does not exist")
    existed = target.exists()
    try:
        with open(target, "ab"):
            pass
    except OSError as error:
        raise FlyError(f"cannot record to {path}: {error.strerror or error}") from None
    if not existed:
        target.unlink(missing_ok=True)
    return target


def _die_with_parent() -> None:  # runs in the child between fork and exec
    try:
        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        libc.prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except OSError:
        pass


class Child:
    """A node started by ``fly`` as ``python -m simulator.cli <command> ...``."""

    def __init__(self, name: str, cli_args: Sequence[str]) -> None:
        self.name = name
        self.process = subprocess.Popen(
            [sys.executable, "-m", "simulator.cli", *cli_args],
            start_new_session=True,
            preexec_fn=_die_with_parent if sys.platform.startswith("linux") else None,
        )

    def exited(self) -> int | None:
        """The exit code if the node has stopped, else None."""
        return self.process.poll()

    def stop(self, wait_s: float) -> int:
        """Wait up to ``wait_s`` for the node to exit by itself, then SIGTERM it, then SIGKILL it."""
        for action in (None, self.process.terminate, self.process.kill):
            if action is not None:
                action()
            try:
                return self.process.wait(timeout=wait_s if action is None else CHILD_STOP_TIMEOUT_S)
            except subprocess.TimeoutExpired:
                continue
        return self.process.wait()


def _scenario_config(args: argparse.Namespace) -> SimConfig:
    """The scenario's SimConfig with the run name and the --fast, --duration and --seed of ``args``, and
    ``--pilot`` when the scenario names no pilot (the same scenario flown by different pilots is the
    usual experiment); FlyError for another option the scenario sets (``args.flight_defaults``: those
    options' defaults)."""
    from simulator.scenario import load_scenario

    config = load_scenario(args.scenario).config
    defaults = getattr(args, "flight_defaults", {})
    given = [f"--{name}" for name, default in defaults.items() if getattr(args, name) != default]
    pilot = args.pilot if "--pilot" in given and config.pilot is None else config.pilot
    given = [option for option in given if option != "--pilot" or config.pilot is not None]
    if given:
        raise FlyError(f"{', '.join(given)}: set by the scenario {args.scenario}; edit the scenario instead")
    return replace(
        config,
        run=args.run,
        pilot=pilot,
        mode="fast" if args.fast else config.mode,
        duration_s=config.duration_s if args.duration is None else args.duration,
        seed=config.seed if args.seed is None else args.seed,
        control_delay_s=config.control_delay_s if args.control_delay is None else args.control_delay,
        sp_damping_scale=config.sp_damping_scale if args.sp_damping_scale is None else args.sp_damping_scale,
    )


def _config_from_args(args: argparse.Namespace) -> SimConfig:
    if getattr(args, "scenario", None):
        return _scenario_config(args)
    return SimConfig(
        aircraft=args.aircraft,
        rate_hz=args.rate,
        mode="fast" if args.fast else "realtime",
        duration_s=args.duration,
        seed=0 if args.seed is None else args.seed,
        run=args.run,
        altitude_m=args.altitude,
        tas_mps=args.speed,
        wind_ned_mps=args.wind,
        turbulence=args.turbulence,
        integrator=args.integrator,
        pilot=args.pilot,
        cueing=args.cueing,
        platform=args.platform,
        control_delay_s=0.0 if args.control_delay is None else args.control_delay,
        sp_damping_scale=1.0 if args.sp_damping_scale is None else args.sp_damping_scale,
        flap_deg=args.flaps,
    )


def _print_summary(summary: RunSummary) -> None:
    factor = summary.sim_time_s / summary.wall_time_s if summary.wall_time_s > 0 else float("inf")
    print(
        f"flightloop: {summary.end_reason}: {summary.ticks} ticks, {summary.sim_time_s:.3f} s sim time in "
        f"{summary.wall_time_s:.3f} s wall ({factor:.1f}x real time), {summary.overruns} overruns, "
        f"{summary.slips} slips, {summary.rejected_messages} rejected messages",
        flush=True,
    )


QUIET_EVENTS = frozenset({messages.RUN_STARTED, messages.RUN_ENDED})
"""Event kinds the console does not repeat (the command's own lines say when the flight starts and ends)."""


class EventPrinter:
    """Prints the run's Events on the console, one line each (sim time, kind, text), from a thread of
    its own: the bus delivers an Event inside the loop's publish call, which only queues it here, so a
    console that blocks (a paused terminal, a full pipe) never holds the loop up."""

    def __init__(self, session: zenoh.Session, run: str) -> None:
        self._lines: queue.SimpleQueue[str | None] = queue.SimpleQueue()
        self._thread = threading.Thread(target=self._print, name="event-printer", daemon=True)
        self._thread.start()
        self._subscriber = session.declare_subscriber(key(run, "events"), self._on_sample)

    def _on_sample(self, sample: zenoh.Sample) -> None:
        try:
            event = messages.decode(sample.payload.to_bytes(), messages.Event)
        except msgspec.MsgspecError:  # another node's bad message: not the console's to judge
            return
        if event.kind not in QUIET_EVENTS:
            text = f": {event.text}" if event.text else ""
            self._lines.put(f"flightloop: {event.t_ns / 1e9:.2f} s {event.kind}{text}")

    def _print(self) -> None:
        while (line := self._lines.get()) is not None:
            print(line, flush=True)

    def close(self, timeout_s: float = 2.0) -> None:
        """Stop listening; print what is queued (waiting at most ``timeout_s``)."""
        self._subscriber.undeclare()
        self._lines.put(None)
        self._thread.join(timeout_s)


def _design_autopilot(node: SimNode) -> None:
    """Build the run's control law now (its design takes a second or two), so the first autopilot
    command of the flight is answered at once and never competes with the loop for the CPU. A law
    that cannot fly this aircraft is reported and the flight goes on without it (commands then get
    the same error)."""
    started = time.perf_counter()
    try:
        node.autopilot.build()
    except ValueError as error:
        print(f"flightloop: warning: no {node.autopilot.law_name} autopilot: {error}", flush=True)
        return
    took_s = time.perf_counter() - started
    print(f"flightloop: {node.autopilot.law_name} autopilot designed in {took_s:.1f} s", flush=True)


def fly(args: argparse.Namespace) -> int:
    """Run a flight as the command line asked; returns the process exit code."""
    config = _config_from_args(args)
    record_path = check_record_path(args.record) if args.record else None
    if not args.headless:  # one line now, not the viewer's own and its exit code after the design
        check_can_listen(args.host, args.port, "the 3D view")
    session = open_session(args.bus)
    stop = threading.Event()
    previous = {sig: signal.signal(sig, lambda *_: stop.set()) for sig in (signal.SIGINT, signal.SIGTERM)}
    children: dict[str, Child] = {}
    recorder_code = 0
    try:
        node = SimNode(config, session)
        common = ["--bus", args.bus, "--run", args.run]
        if record_path is not None:
            children["recorder"] = Child("recorder", ["record", *common, "--out", str(record_path)])
        if not args.headless:
            viewer_args = ["view", *common, "--host", args.host, "--port", str(args.port)]
            children["viewer"] = Child("viewer", viewer_args)

        def give_up() -> str | None:
            if stop.is_set():
                return "stopped before the flight started"
            for child in children.values():
                if (code := child.exited()) is not None:
                    return f"the {child.name} exited (code {code}) before joining the run"
            return None

        _design_autopilot(node)  # while the children start
        external = [name.strip() for name in args.wait_for.split(",") if name.strip()]
        wait_for_nodes(session, args.run, [*children, *external], JOIN_TIMEOUT_S, give_up)
        mode = "as fast as possible" if config.mode == "fast" else "in real time"
        what = config.aircraft if not config.scenario else f"{Path(config.scenario).stem} ({config.aircraft})"
        print(f"flightloop: flying {what} at {config.rate_hz:g} Hz {mode}; Ctrl-C stops")
        events = EventPrinter(session, args.run)
        summary = node.run(stop)
        events.close()
        _print_summary(summary)
        for name in ("recorder", "viewer"):
            if name in children:
                died_early = children[name].exited()
                if died_early is not None and died_early != 0:
                    print(f"flightloop: warning: the {name} died during the flight (code {died_early})")
        if "recorder" in children:
            recorder_code = children.pop("recorder").stop(RECORDER_FINISH_TIMEOUT_S)
            if recorder_code == 0:
                print(f"flightloop: recorded {record_path}", flush=True)
        node.close()
    finally:
        for child in children.values():
            child.stop(0.0)
        session.close()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    if recorder_code != 0:
        raise FlyError(f"the recorder failed (code {recorder_code}); {record_path} may be incomplete")
    return 0
