"""Scripted pilots: a timeline of control inputs, each started by a trigger, evaluated tick by tick.

A :class:`Script` is immutable data: a tuple of :class:`ControlInput` (a shape on one control axis,
with amplitude and timing) and the :class:`Trigger` that starts each. What changes while a script runs
is a :class:`ScriptState` (the time each input was started, ``None`` until its trigger fires). One pure
function advances both::

    state = initial_state(script)
    state, out = scripted_input(script, state, Conditions(t_s, altitude_change_m, airspeed_mps))

``out`` (:class:`ScriptedInput`) holds normalised stick and pedal deflections (−1..1, added to the trim
by the sim, +stick_pitch is aft stick), a throttle change from trim and a flap lever change from the
run's start (each ``None`` while no input on it has started). Inputs on the same axis add; the stick
and pedal sums are clipped to −1..1. An input marked ``disturbance`` is not the pilot's: it is a
forcing on the control axis (a tracking task's disturbance), summed apart in ``out.disturbance`` for
the caller to add to whatever pilot flies (the script's, a synthetic or a human one).

A script may also hold :class:`Marker` entries: instants on the timeline, started by the same triggers,
that the caller acts on (the sim engages an autopilot mode or starts a gust there; this library does not
know what they mean). ``out.markers`` lists the markers whose time has come at this call, each once.

Shapes (τ = time since the input started, A = amplitude, w = ``width_s``, T = ``duration_s``):

* ``step``: A for τ ≥ 0 (held for T if given, else to the end of the run).
* ``pulse``: A for 0 ≤ τ < w.
* ``doublet``: +A for w, then −A for w.
* ``3-2-1-1``: +A for 3w, −A for 2w, +A for w, −A for w (7w in all).
* ``ramp``: A·τ/T up to τ = T, then A held.
* ``sweep``: A·sin φ(τ) for τ < T, the frequency rising linearly from ``omega_start_rad_s`` to
  ``omega_end_rad_s`` (φ = ω0 τ + (ω1 − ω0) τ²/(2T)).
* ``sum-of-sines``: A·Σ aᵢ sin(ωᵢ τ + φᵢ) for τ < T (``omegas_rad_s``, ``amplitudes``, ``phases_rad``).

Triggers (the first time the condition holds, plus ``delay_s``): ``time`` (sim time ≥ value, s),
``altitude_change_above`` / ``altitude_change_below`` (altitude minus the altitude at the start of the
run, m), ``height_above`` / ``height_below`` (height above the ground, m: a radio altimeter's),
``airspeed_above`` / ``airspeed_below`` (true airspeed, m/s), ``after`` (the named input of the
script has ended, the named marker has happened, or the name is in ``Conditions.events``). Inputs, then
markers, are resolved in order each tick, so an entry started by a later one (or an input started by a
marker) starts one tick after its trigger fires.

The file format (TOML) that ``simulator.pilot_script`` loads is described in
``simulator/data/scripts/README.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

AXES = ("stick_pitch", "stick_roll", "pedal", "throttle", "brake", "flaps")
"""Control axes a script drives: normalised stick and pedal, throttle (change from trim, 0..1 scale),
the wheel brakes (0 released .. 1 full, clipped to that) and the flap lever (deg of flap, from where the
run starts them; at least 0, the aircraft's range limits it)."""
DISTURBANCE_AXES = AXES[:3]
"""Axes a disturbance input may act on (the inceptors a pilot closes a loop with)."""

SHAPES = ("step", "pulse", "doublet", "3-2-1-1", "ramp", "sweep", "sum-of-sines")
"""Input shapes, see the module docstring."""

EDGE_TOLERANCE = 1e-9
"""Tolerance (in input widths) on segment edges: sim time k·dt lands on an edge only up to rounding."""

TriggerKind = Literal[
    "time",
    "altitude_change_above",
    "altitude_change_below",
    "height_above",
    "height_below",
    "airspeed_above",
    "airspeed_below",
    "after",
    "event",
]
TRIGGER_KINDS: tuple[str, ...] = TriggerKind.__args__


@dataclass(frozen=True)
class Trigger:
    """Starts an input ``delay_s`` seconds after ``kind`` first holds for ``value`` (s, m, m/s or a name)."""

    kind: TriggerKind = "time"
    value: float | str = 0.0
    delay_s: float = 0.0


@dataclass(frozen=True)
class ControlInput:
    """One shape on one axis; lengths in s, frequencies in rad/s, amplitude in normalised units."""

    axis: str
    shape: str
    amplitude: float
    start: Trigger = field(default_factory=Trigger)
    width_s: float = 1.0
    duration_s: float | None = None
    omega_start_rad_s: float = 0.0
    omega_end_rad_s: float = 0.0
    omegas_rad_s: tuple[float, ...] = ()
    amplitudes: tuple[float, ...] = ()
    phases_rad: tuple[float, ...] = ()
    name: str = ""
    disturbance: bool = False
    """A forcing on the axis, added to whatever pilot flies, not a pilot's input (stick axes only)."""

    def __post_init__(self) -> None:
        if self.disturbance and self.axis not in DISTURBANCE_AXES:
            raise ValueError(f"a disturbance acts on {', '.join(DISTURBANCE_AXES)}, not {self.axis}")
        if self.axis not in AXES:
            raise ValueError(f"axis {self.axis!r} is not one of {', '.join(AXES)}")
        if self.shape not in SHAPES:
            raise ValueError(f"shape {self.shape!r} is not one of {', '.join(SHAPES)}")
        if not self.width_s > 0:
            raise ValueError(f"width_s must be > 0 s, got {self.width_s}")
        needs_duration = self.shape in ("ramp", "sweep", "sum-of-sines")
        if self.duration_s is None and needs_duration:
            raise ValueError(f"shape {self.shape!r} needs duration_s")
        if self.duration_s is not None and not self.duration_s > 0:
            raise ValueError(f"duration_s must be > 0 s, got {self.duration_s}")
        if self.shape == "sum-of-sines" and not (
            len(self.omegas_rad_s) == len(self.amplitudes) == len(self.phases_rad) > 0
        ):
            raise ValueError("sum-of-sines needs omegas_rad_s, amplitudes and phases_rad of one length ≥ 1")

    @property
    def length_s(self) -> float:
        """How long the input lasts once started (s); ``inf`` for a step without a duration."""
        if self.shape == "pulse":
            return self.width_s
        if self.shape == "doublet":
            return 2 * self.width_s
        if self.shape == "3-2-1-1":
            return 7 * self.width_s
        if self.shape in ("sweep", "sum-of-sines") or (self.shape == "step" and self.duration_s):
            return float(self.duration_s)
        return math.inf  # step without duration, ramp (held at its end value)

    def ended(self, tau_s: float) -> bool:
        """True once the input is over, ``tau_s`` seconds after it started (never for an endless input)."""
        return tau_s / self.width_s + EDGE_TOLERANCE >= self.length_s / self.width_s

    def value(self, tau_s: float) -> float:
        """The input ``tau_s`` seconds after it started (0 before it starts and after it ends).

        Segment edges are found in units of ``width_s`` with a 1e-9 tolerance, so a sample that falls on
        an edge up to rounding (t = k·dt) belongs to the segment that starts there.
        """
        widths = tau_s / self.width_s + EDGE_TOLERANCE
        if widths < 0 or self.ended(tau_s):
            return 0.0
        a = self.amplitude
        if self.shape in ("step", "pulse"):
            return a
        if self.shape == "doublet":
            return a if widths < 1 else -a
        if self.shape == "3-2-1-1":
            return a * (1.0, 1.0, 1.0, -1.0, -1.0, 1.0, -1.0)[int(widths)]
        if self.shape == "ramp":
            return a * min(tau_s / self.duration_s, 1.0)
        if self.shape == "sweep":
            w0, w1, length = self.omega_start_rad_s, self.omega_end_rad_s, self.duration_s
            return a * math.sin(w0 * tau_s + (w1 - w0) * tau_s**2 / (2 * length))
        return a * sum(
            ai * math.sin(wi * tau_s + pi)
            for wi, ai, pi in zip(self.omegas_rad_s, self.amplitudes, self.phases_rad, strict=True)
        )


@dataclass(frozen=True)
class Marker:
    """An instant on the timeline for the caller to act on: it happens when its trigger fires (plus the
    delay, s); it has no length, so an ``after`` trigger on its ``name`` fires when it happens."""

    start: Trigger = field(default_factory=Trigger)
    name: str = ""


@dataclass(frozen=True)
class Script:
    """A scripted pilot: its inputs and markers in file order, and a name for the logs."""

    inputs: tuple[ControlInput, ...]
    name: str = "script"
    markers: tuple[Marker, ...] = ()


@dataclass(frozen=True)
class Conditions:
    """What triggers look at: sim time (s), altitude change since the start (m), true airspeed (m/s),
    height above the ground (m; ``inf``: not known, no height trigger fires), the names that ended
    (``events``, for ``after``) and the kinds of the caller's events seen so far (``sim_events``, for
    ``event`` triggers: e.g. a simulator's ``turbulence`` or ``autopilot``)."""

    t_s: float
    altitude_change_m: float = 0.0
    airspeed_mps: float = 0.0
    height_m: float = math.inf
    events: frozenset[str] = frozenset()
    sim_events: frozenset[str] = frozenset()


@dataclass(frozen=True)
class ScriptState:
    """When each input (and marker) of the script started (sim time, s), ``None`` while its trigger has
    not fired; which markers have happened (been reported in ``ScriptedInput.markers``)."""

    start_times_s: tuple[float | None, ...]
    marker_times_s: tuple[float | None, ...] = ()
    markers_done: tuple[bool, ...] = ()


@dataclass(frozen=True)
class ScriptedInput:
    """The script's controls: normalised deflections added to trim, throttle change (None: untouched),
    wheel brakes (0..1), flap lever change from the run's start (deg; None: untouched); the indices (in
    ``Script.markers``) of the markers that happen at this call."""

    stick_pitch: float = 0.0
    stick_roll: float = 0.0
    pedal: float = 0.0
    throttle_delta: float | None = None
    brake: float = 0.0
    flaps_delta_deg: float | None = None
    markers: tuple[int, ...] = ()
    disturbance: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """The disturbance inputs' sums on (stick_pitch, stick_roll, pedal), not in the fields above."""


def initial_state(script: Script) -> ScriptState:
    """No input started yet, no marker happened."""
    count = len(script.markers)
    return ScriptState((None,) * len(script.inputs), (None,) * count, (False,) * count)


def _fired(trigger: Trigger, conditions: Conditions, ended: set[str]) -> bool:
    kind, value = trigger.kind, trigger.value
    if kind == "after":
        return value in ended or value in conditions.events
    if kind == "event":
        return value in conditions.sim_events
    return {
        "time": conditions.t_s >= value,
        "altitude_change_above": conditions.altitude_change_m > value,
        "altitude_change_below": conditions.altitude_change_m < value,
        "height_above": conditions.height_m > value,
        "height_below": conditions.height_m < value,
        "airspeed_above": conditions.airspeed_mps > value,
        "airspeed_below": conditions.airspeed_mps < value,
    }[kind]


def _start_time(trigger: Trigger, t_s: float) -> float:
    """When an entry whose trigger fires at ``t_s`` starts (time triggers at their value, plus delay)."""
    return (float(trigger.value) if trigger.kind == "time" else t_s) + trigger.delay_s


def _clip(value: float) -> float:
    return min(1.0, max(-1.0, value))


def _ended(script: Script, state: ScriptState, t_s: float) -> set[str]:
    """Names of the entries over at ``t_s`` by ``state``: inputs ended, markers happened (so an entry
    started ``after`` a later one in the file sees it one call later, not never)."""
    names = {
        item.name
        for item, start in zip(script.inputs, state.start_times_s, strict=True)
        if item.name and start is not None and item.ended(t_s - start)
    }
    names.update(
        m.name for m, done in zip(script.markers, state.markers_done, strict=True) if m.name and done
    )
    return names


def scripted_input(
    script: Script, state: ScriptState, conditions: Conditions
) -> tuple[ScriptState, ScriptedInput]:
    """Fire the triggers that hold at ``conditions`` and return the new state and the controls at its time.

    An input whose trigger fires now starts at ``conditions.t_s + delay_s`` (time triggers at their
    value + delay, so a time-triggered input does not depend on the tick it is noticed at). A marker
    happens at the first call whose time has reached its start (up to ``EDGE_TOLERANCE`` s of rounding).
    """
    t = conditions.t_s
    starts = list(state.start_times_s)
    ended = _ended(script, state, t)
    totals = dict.fromkeys(AXES, 0.0)
    forcing = dict.fromkeys(DISTURBANCE_AXES, 0.0)
    active: set[str] = set()  # the axes with an input started (throttle and flaps: None until then)
    for i, item in enumerate(script.inputs):
        if starts[i] is None and _fired(item.start, conditions, ended):
            starts[i] = _start_time(item.start, t)
        start = starts[i]
        if start is None:
            continue
        tau = t - start
        if item.name and item.ended(tau):
            ended.add(item.name)
        if tau >= 0 and item.disturbance:
            forcing[item.axis] += item.value(tau)
        elif tau >= 0:
            totals[item.axis] += item.value(tau)
            active.add(item.axis)
    marker_starts, done = list(state.marker_times_s), list(state.markers_done)
    happening = []
    for i, marker in enumerate(script.markers):
        if marker_starts[i] is None and _fired(marker.start, conditions, ended):
            marker_starts[i] = _start_time(marker.start, t)
        start = marker_starts[i]
        if start is not None and t + EDGE_TOLERANCE >= start:
            if not done[i]:
                done[i] = True
                happening.append(i)
            if marker.name:
                ended.add(marker.name)
    out = ScriptedInput(
        _clip(totals["stick_pitch"]),
        _clip(totals["stick_roll"]),
        _clip(totals["pedal"]),
        totals["throttle"] if "throttle" in active else None,
        min(1.0, max(0.0, totals["brake"])),
        totals["flaps"] if "flaps" in active else None,
        tuple(happening),
        (forcing["stick_pitch"], forcing["stick_roll"], forcing["pedal"]),
    )
    new = ScriptState(tuple(starts), tuple(marker_starts), tuple(done))
    return (state if new == state else new), out
