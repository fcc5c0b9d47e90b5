"""The F-16 reference autopilot's verification: trim hold and the four manoeuvres of NASA's F-16 autopilot
check cases, flown by the ``f16_daveml`` law on the nonlinear airframe, with their step-response figures.

The condition is the design point of ``F16_control.dml``: 10,013 ft (3052 m), Mach 0.525, wings level,
heading north, CG 25 % MAC, on :func:`simulator.autopilot.f16_reference.checkcase_f16`. The autopilot
is engaged at t = 0 holding the trim; each manoeuvre then commands, at its time: +100 ft of altitude
(t = 5 s), −5 KEAS (t = 5 s; the issue gives no time for it, we take the altitude step's), +15° of
heading (t = 15 s), the capture of a course line 2000 ft to the right of the flight path (t = 20 s).
Plain loop: State message of the tick → law → ``airframe.step`` (RK4), still air.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

from simulator import airframe
from simulator.aircraft import AircraftModel
from simulator.atmosphere import RHO0_KGPM3, isa
from simulator.autopilot.f16_reference import F16DaveMLLaw
from simulator.daveml.aircraft import FT_M
from simulator.messages import AutopilotRequest, State
from simulator.sim_node import state_message
from simulator.trim import FlightCondition, TrimResult, trim
from simulator.turbulence import KT_MPS

ALTITUDE_M = 10_013.0 * FT_M
MACH = 0.525


def verification_trim(model: AircraftModel) -> TrimResult:
    """Level trim of the F-16 ``model`` at the file's design point (10,013 ft, Mach 0.525)."""
    return trim(model, FlightCondition(ALTITUDE_M, MACH * isa(ALTITUDE_M).speed_of_sound_mps))


@dataclass
class History:
    """Time histories of a flight (one sample per tick, before the tick's step)."""

    t_s: list[float] = field(default_factory=list)
    altitude_ft: list[float] = field(default_factory=list)
    keas: list[float] = field(default_factory=list)
    heading_deg: list[float] = field(default_factory=list)
    cross_track_ft: list[float] = field(default_factory=list)
    """Distance to the right of the initial track line through the start point, ft."""
    bank_deg: list[float] = field(default_factory=list)
    throttle: list[float] = field(default_factory=list)

    def signal(self, name: str) -> list[float]:
        """One of the histories by field name."""
        return getattr(self, name)


@dataclass(frozen=True)
class Manoeuvre:
    """A command at ``t_command_s`` changing ``signal`` by ``step`` (the signal's unit); settled when
    within ``band`` of the target for good."""

    name: str
    t_command_s: float
    duration_s: float
    signal: str
    step: float
    band: float

    def request(self, state: State, start: State) -> AutopilotRequest:
        """The autopilot request that makes this manoeuvre from ``state`` (``start``: the flight's first
        State, whose track defines the cross track)."""
        if self.signal == "altitude_ft":
            return AutopilotRequest(targets={"altitude_m": state.h_msl_m + self.step * FT_M})
        if self.signal == "keas":
            eas = math.sqrt(2.0 * state.qbar_pa / RHO0_KGPM3)
            return AutopilotRequest(targets={"eas_mps": eas + self.step * KT_MPS})
        if self.signal == "heading_deg":
            return AutopilotRequest(targets={"heading_rad": state.euler_rad[2] + math.radians(self.step)})
        course = start.euler_rad[2]
        right = self.step * FT_M
        north, east = start.position_ned_m[0], start.position_ned_m[1]
        return AutopilotRequest(
            engage=("course",),
            targets={
                "course_rad": course,
                "course_north_m": north - right * math.sin(course),
                "course_east_m": east + right * math.cos(course),
            },
        )


MANOEUVRES = (
    Manoeuvre("altitude +100 ft", 5.0, 60.0, "altitude_ft", 100.0, 2.0),
    Manoeuvre("airspeed -5 KEAS", 5.0, 60.0, "keas", -5.0, 0.1),
    Manoeuvre("heading +15 deg", 15.0, 60.0, "heading_deg", 15.0, 0.3),
    Manoeuvre("lateral offset 2000 ft", 20.0, 100.0, "cross_track_ft", 2000.0, 40.0),
)
"""The four verification manoeuvres; bands are 2 % of the step."""


@dataclass(frozen=True)
class StepFigures:
    """How a step was followed (the signal's unit; times s from the command)."""

    target: float
    final_error: float
    overshoot: float
    """Largest excursion beyond the target in the step's direction (0 if none)."""
    settling_time_s: float
    """From the command until the signal stays within the band (inf if it never does)."""
    max_bank_deg: float


def fly(
    law: F16DaveMLLaw,
    model: AircraftModel,
    trimmed: TrimResult,
    dt_s: float,
    duration_s: float,
    events: Sequence[tuple[float, Manoeuvre]] = (),
) -> History:
    """Fly ``model`` from ``trimmed`` for ``duration_s`` with ``law``'s autopilot engaged at t = 0
    holding the trim; each event's manoeuvre is requested at the first tick at or after its time."""
    dt_ns = round(dt_s * 1e9)
    x, controls = trimmed.state, trimmed.controls
    start = state_message(model, x, controls, 0, dt_ns)
    law.disengage_all("new flight")
    law.request(AutopilotRequest(engage=("autopilot",)), start)
    pending = sorted(((round(t / dt_s), m) for t, m in events), key=lambda e: e[0])
    course = start.euler_rad[2]
    north0, east0 = start.position_ned_m[0], start.position_ned_m[1]
    history = History()
    for tick in range(round(duration_s / dt_s)):
        state = state_message(model, x, controls, tick, dt_ns)
        while pending and pending[0][0] <= tick:
            law.request(pending.pop(0)[1].request(state, start), state)
        controls = law.update(state, trimmed.controls)
        x = airframe.step(model, x, controls, dt_s)
        dn, de = state.position_ned_m[0] - north0, state.position_ned_m[1] - east0
        history.t_s.append(tick * dt_s)
        history.altitude_ft.append(state.h_msl_m / FT_M)
        history.keas.append(math.sqrt(2.0 * state.qbar_pa / RHO0_KGPM3) / KT_MPS)
        history.heading_deg.append(math.degrees(state.euler_rad[2]))
        history.cross_track_ft.append((de * math.cos(course) - dn * math.sin(course)) / FT_M)
        history.bank_deg.append(math.degrees(state.euler_rad[0]))
        history.throttle.append(controls.throttle)
    return history


def step_figures(history: History, manoeuvre: Manoeuvre) -> StepFigures:
    """Overshoot, settling time and final error of ``manoeuvre`` in ``history``."""
    t, y = history.t_s, history.signal(manoeuvre.signal)
    k0 = next(k for k, tk in enumerate(t) if tk >= manoeuvre.t_command_s - 1e-9)
    target = y[k0] + manoeuvre.step
    direction = 1.0 if manoeuvre.step > 0.0 else -1.0
    overshoot = max(0.0, max(direction * (v - target) for v in y[k0:]))
    settled = len(t)
    while settled > k0 and abs(y[settled - 1] - target) <= manoeuvre.band:
        settled -= 1
    settling = math.inf if settled == len(t) else t[min(settled, len(t) - 1)] - t[k0]
    return StepFigures(
        target=target,
        final_error=y[-1] - target,
        overshoot=overshoot,
        settling_time_s=settling,
        max_bank_deg=max(abs(b) for b in history.bank_deg),
    )
