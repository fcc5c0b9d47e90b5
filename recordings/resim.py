"""Re-simulation: fly a recording's controls through the airframe again and compare with the log.

The aircraft is loaded and trimmed again from the log's RunInfo (its key, trim altitude and true
airspeed); then, for every logged State in ``seq`` order, the State of the re-simulated airframe at
that tick is built with the controls the sim applied (``State.controls``: the state logged at tick k
is the one the tick starts from, with the controls it applies) and compared with the logged one as
encoded JSON bytes, and the airframe is stepped by ``dt``. A fast-mode run with the same seed is
identical bit for bit; the first difference is reported field by field.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

import msgspec

from recordings.reader import RecordingError, read_messages, read_summary
from simulator import airframe, bus
from simulator.aircraft import load_aircraft
from simulator.messages import RunInfo, State, decode, encode
from simulator.sim_node import state_message
from simulator.trim import trim_straight_level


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


def resimulate(path: str | os.PathLike[str]) -> ResimResult:
    """Re-simulate the recording at ``path``; RecordingError if it has no RunInfo or States."""
    name = os.fspath(path)
    run = read_summary(path).metadata.get("flightloop", {}).get("run")
    if run is None:
        raise RecordingError(f"{name}: not a flightloop recording (no 'flightloop' metadata)")
    info: RunInfo | None = None
    states: list[tuple[int, bytes]] = []
    for topic, _log, _pub, payload in read_messages(path):
        if topic == bus.key(run, "run") and info is None:
            info = decode(payload, RunInfo)
        elif topic == bus.key(run, "state"):
            try:
                states.append((decode(payload, State).seq, payload))
            except (msgspec.DecodeError, msgspec.ValidationError):
                continue
    if info is None or not states:
        raise RecordingError(f"{name}: needs the run's RunInfo and States to re-simulate")
    states.sort()
    model = load_aircraft(info.aircraft)
    x = trim_straight_level(model, info.trim_altitude_m, info.trim_tas_mps).state
    dt_s = info.dt_ns * 1e-9
    identical = 0
    tick = 0
    for seq, payload in states:
        logged = decode(payload, State)
        if seq != tick:  # a tick missing from the log: its controls are unknown, so stop here
            return ResimResult(len(states), identical, seq, {"seq": (seq, tick)})
        mine = state_message(model, x, logged.controls, tick, info.dt_ns)
        if encode(mine) != payload:
            differences = {
                f: (getattr(logged, f), getattr(mine, f))
                for f in logged.__struct_fields__
                if getattr(logged, f) != getattr(mine, f)
            }
            return ResimResult(len(states), identical, seq, differences)
        identical += 1
        x = airframe.step(model, x, logged.controls, dt_s)
        tick += 1
    return ResimResult(compared=len(states), identical=identical)
