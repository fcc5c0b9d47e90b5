"""Re-simulation: fly a recording's controls through the airframe again and compare with the log.

The run is rebuilt from the log: its scenario (the attached file) or, for a ``fly`` run, its RunInfo
(aircraft, trim altitude and airspeed, steady wind, turbulence, seed, rate); then the same
:class:`simulator.flight.Flight` the sim flew is flown again. For every logged State in ``seq`` order,
the State of the re-simulated airframe at that tick is built with the controls the sim applied
(``State.controls``: the state logged at tick k is the one the tick starts from, with the controls it
applies) in the air's motion of the tick (wind and seeded turbulence, stepped in the same order), and
compared with the logged one as encoded JSON bytes; resets in the log's events put the airframe back at
its start, as the sim did. A fast-mode run with the same seed is identical bit for bit; the first
difference is reported field by field. A run whose turbulence was switched live (by the ``turbulence``
command or by its pilot script) or whose pilot script started a gust is refused (neither is replayed).
States of an earlier schema version are upgraded on read (:mod:`recordings.upgrade`), and States are
compared on what they recorded: a field a logged State leaves None (unavailable: not recorded) is left
out of the comparison.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field, replace
from pathlib import Path

import msgspec

from recordings.reader import RecordingError, read_attachments, read_summary
from recordings.upgrade import Upgrader
from simulator import bus
from simulator.flight import Flight
from simulator.messages import Event, RunInfo, State, decode, encode
from simulator.sim_node import SimConfig


@dataclass(frozen=True)
class ResimResult:
    """How the re-simulation compared with the log."""

    compared: int
    identical: int
    first_mismatch_seq: int | None = None
    differences: dict[str, tuple[object, object]] = field(default_factory=dict)
    """At the first mismatch: field -> (logged, re-simulated)."""

    @property
    def all_identical(self) -> bool:
        return self.compared > 0 and self.identical == self.compared


def run_config(info: RunInfo, path: str | os.PathLike[str]) -> SimConfig:
    """The configuration a recorded run flew: its attached scenario's, or one built from RunInfo (the
    aircraft as it started: its flaps; the controls it flew, flaps' positions included, are the log's)."""
    if not info.scenario:
        return SimConfig(
            aircraft=info.aircraft, rate_hz=info.rate_hz, seed=info.seed, altitude_m=info.trim_altitude_m,
            tas_mps=info.trim_tas_mps, wind_ned_mps=info.wind_ned_mps, turbulence=info.turbulence,  # type: ignore[arg-type]
            turbulence_model=info.turbulence_model, integrator=info.integrator,  # type: ignore[arg-type]
            flap_deg=info.flap_deg,
        )  # fmt: skip
    return replace(
        attached_scenario(info.scenario, path), rate_hz=info.rate_hz, seed=info.seed,
        integrator=info.integrator,  # type: ignore[arg-type]
    )  # fmt: skip


def attached_scenario(scenario: str, path: str | os.PathLike[str]) -> SimConfig:
    """The configuration of ``scenario``, the scenario a recorded run flew, from its copy attached to
    the log at ``path``; RecordingError if the log has none or it does not parse."""
    from simulator.scenario import ScenarioError, parse_scenario

    name = os.fspath(path)
    files = [(n, data) for n, _media, data in read_attachments(path) if n.startswith("scenario/")]
    if not files:
        raise RecordingError(f"{name}: the run flew scenario {scenario!r}, but the log has no copy of it")
    attached, data = files[0]
    try:
        return parse_scenario(data.decode("utf-8"), Path(attached)).config
    except (ScenarioError, UnicodeDecodeError) as error:
        raise RecordingError(f"{name}: its scenario attachment {attached}: {error}") from None


def resimulate(path: str | os.PathLike[str]) -> ResimResult:
    """Re-simulate the recording at ``path``; RecordingError if it has no RunInfo or States."""
    name = os.fspath(path)
    run = read_summary(path).metadata.get("flightloop", {}).get("run")
    if run is None:
        raise RecordingError(f"{name}: not a flightloop recording (no 'flightloop' metadata)")
    info: RunInfo | None = None
    states: list[tuple[int, bytes]] = []
    events: list[Event] = []
    upgrader = Upgrader(path)
    for topic, _log, _pub, payload in upgrader.read():
        if topic == bus.key(run, "run"):
            if info is not None:
                loaded = decode(payload, RunInfo)
                raise RecordingError(
                    f"{name}: the run loaded {loaded.aircraft} at {loaded.t_ns / 1e9:g} s (a load command); "
                    "re-simulation covers a run of one configuration"
                )
            info = decode(payload, RunInfo)
        elif topic == bus.key(run, "events"):
            try:
                events.append(decode(payload, Event))
            except (msgspec.DecodeError, msgspec.ValidationError):
                continue
        elif topic == bus.key(run, "state"):
            try:
                states.append((decode(payload, State).seq, payload))
            except (msgspec.DecodeError, msgspec.ValidationError):
                continue
    if info is None or not states:
        raise RecordingError(f"{name}: needs the run's RunInfo and States to re-simulate")
    states.sort()
    flight = Flight(run_config(info, path))
    if flight.dt_ns != info.dt_ns:
        raise RecordingError(
            f"{name}: the rebuilt run ticks every {flight.dt_ns} ns, the log every {info.dt_ns}"
        )
    if switched := [e for e in events if e.kind == "turbulence"]:
        raise RecordingError(
            f"{name}: the turbulence was switched live (by a command or the pilot script) at "
            f"{switched[0].t_ns / 1e9:g} s; re-simulation does not replay turbulence switches"
        )
    if gusts := [e for e in events if e.kind == "gust"]:
        raise RecordingError(
            f"{name}: the pilot script started a gust at {gusts[0].t_ns / 1e9:g} s; re-simulation does not "
            "replay a script's gusts"
        )
    resets = {e.t_ns // info.dt_ns for e in events if e.kind == "reset"}
    model, origin = flight.model, flight.config.origin_lat_lon_deg
    x = flight.initial_state()
    tas_mps = flight.start_tas_mps(x, flight.trim.controls)
    frozen = ""
    identical = 0
    tick = 0
    for seq, payload in states:
        logged = decode(payload, State)
        if seq != tick:  # a tick missing from the log: its controls are unknown, so stop here
            return ResimResult(len(states), identical, seq, {"seq": (seq, tick)})
        if tick in resets:
            x, frozen = flight.initial_state(), ""
        air = flight.air(tick * flight.dt_s, x, tas_mps)
        mine = flight.state_message(model, x, logged.controls, tick, info.dt_ns, air, origin)
        unrecorded = {f: None for f in logged.__struct_fields__ if getattr(logged, f) is None}
        if unrecorded:  # compare what the log recorded
            mine = msgspec.structs.replace(mine, **unrecorded)
        if encode(mine) != payload:
            differences = {
                f: (getattr(logged, f), getattr(mine, f))
                for f in logged.__struct_fields__
                if getattr(logged, f) != getattr(mine, f)
            }
            return ResimResult(len(states), identical, seq, differences)
        identical += 1
        tas_mps = mine.tas_mps
        if not frozen:
            x, frozen = flight.advance(x, logged.controls, air)
        tick += 1
    return ResimResult(compared=len(states), identical=identical)
