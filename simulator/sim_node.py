"""The sim node: one fixed-rate loop that flies the airframe and publishes it on the bus.

Per tick, in this order: take the latest valid pilot input (through the run's added control delay,
:mod:`simulator.control_delay`, when it has one), form the controls, let the autopilot
stage (:mod:`simulator.autopilot.stage`, once any autopilot request came) fly its modes from the tick's
State, publish the state the tick starts from (with the controls it applies), step the airframe by
RK4; with a motion platform,
every N ticks the cueing stage (:mod:`simulator.cueing_stage`) drives it from the published State.
Every ``1/stats_rate_hz`` the loop publishes its own figures (LoopStats). The state published at tick
k has ``t_ns = k * dt_ns``.

Publishing policy: in real time the state publisher drops rather than waits when a subscriber cannot
keep up (the loop never waits on a consumer; the recorder counts any gap from ``seq``); in fast mode
it blocks, so a fast run is as fast as its slowest subscriber and loses nothing.

Pilot input arrives on ``flightloop/<run>/pilot`` (:class:`~simulator.messages.PilotInput`); it is
validated on arrival, a bad message is counted, reported as an ``Event`` and dropped. Without pilot
input the controls stay at trim.

A pilot script (``SimConfig.pilot``, see :mod:`simulator.pilot_source`) is the pilot source of the loop: each
tick its input is computed from the tick's sim time and the State published on the previous tick, inside the
loop, so a fast run is the same bit for bit. Bus pilot input then takes over only while a human holds a stick
or pedal axis beyond ``HUMAN_OVERRIDE_DEFLECTION`` (the script's input resumes, where its timeline has got to,
when the human lets go). Bus input older than ``HUMAN_INPUT_TIMEOUT_S`` of wall time in a real-time run is
dropped (Events ``pilot_input_lost`` / ``pilot_input_resumed``): the run holds the trim, or its script or
autopilot flies, rather than the last deflection of a closed page. The script's actions are applied at the
tick their trigger fires, before the tick's air is computed: an autopilot request through the autopilot stage
(a refusal is an ``autopilot_refused`` Event and the run goes on, as when a pilot's button press is refused),
a turbulence change through the turbulence switch (seeded as the command's), a gust added to the run's wind
(:meth:`simulator.flight.Flight.add_wind`, Event ``gust``). A reset restarts the script's timeline, takes its
gusts away and puts back the configured turbulence if the script changed it.

A wheel meeting the ground with every wheel in the air before (a landing, each bounce of it) is an Event
``touchdown`` at the tick of contact, its text the sink rate, the point on the run's runway, the speeds,
the attitude and the nose's angle to the runway (a crab) (:func:`touchdown_text`; ``on_event =
"touchdown"`` triggers on it).

The run starts from ``SimConfig.start`` (a scenario's, :mod:`simulator.scenario`) or from a straight and
level trim, and a ``reset`` command puts it back there. On the round Earth (``SimConfig.earth =
"wgs84"``) the loop keeps the local state of :mod:`simulator.round_earth` and steps it on the ellipsoid.
The ``turbulence`` command switches the continuous turbulence at the next tick
(:mod:`simulator.turbulence_command`).
"""

from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass, field, replace
from functools import partial
from importlib.metadata import PackageNotFoundError, version
from typing import Any, Literal

import msgspec
import zenoh

from pilot_models.scripted import DISTURBANCE_AXES
from simulator import airframe, messages
from simulator.aircraft import AircraftModel
from simulator.autopilot.stage import AutopilotStage, law_factory
from simulator.bus import DEFAULT_RUN, CommandHandler, key, serve_commands
from simulator.control_delay import ControlDelay, control_delay_ticks
from simulator.cueing_stage import CueingStage, cueing_every_ticks, cueing_handler
from simulator.earth import flat_earth_geodetic_deg
from simulator.flaps import describe
from simulator.flight import Flight
from simulator.gear import touchdown_leg
from simulator.loop import Pacer
from simulator.messages import (
    AutopilotRequest,
    CommandReply,
    Controls,
    Event,
    LoopStats,
    PilotInput,
    RunInfo,
    State,
    TurbulenceRequest,
)
from simulator.pilot_script import Action
from simulator.runway import Runway
from simulator.trim import TrimResult
from simulator.variable_stability import ShortPeriodFeedback, short_period_feedback
from simulator.wind import WindComponent

BAD_MESSAGE_REPORT_INTERVAL_S = 1.0
HUMAN_OVERRIDE_DEFLECTION = 0.05
"""|stick_pitch|, |stick_roll| or |pedal| of bus input beyond which a human overrides a pilot script."""
HUMAN_INPUT_TIMEOUT_S = 1.0
"""Wall time (s) without a new pilot input on the bus after which a real-time run stops flying the last
one and holds the trim (or its script or autopilot flies on): the cockpit page sends 50 input frames a
second once the pilot has touched a control, so a second of silence is a closed page, a dead cockpit
process or a lost link, not a pilot holding still."""


def flightloop_version() -> str:
    """The installed flightloop version, or ``"unknown"`` when running from a bare source tree."""
    try:
        return version("flightloop")
    except PackageNotFoundError:
        return "unknown"


@dataclass(frozen=True)
class SimConfig:
    """What to fly and how. Altitude (m) and true airspeed (m/s) default to the aircraft's trim."""

    aircraft: str = "navion"
    rate_hz: float = 500.0
    mode: Literal["realtime", "fast"] = "realtime"
    duration_s: float | None = None
    seed: int = 0
    run: str = DEFAULT_RUN
    altitude_m: float | None = None
    tas_mps: float | None = None
    stats_rate_hz: float = 10.0
    pilot: str | None = None
    """Pilot script (path or shipped name, ``simulator/data/scripts/``) flying the run; None: bus only."""
    wind_ned_mps: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """Steady wind, the air's velocity over the ground (north, east, down), m/s."""
    turbulence: Literal["none", "light", "moderate", "severe"] = "none"
    """MIL-F-8785C severity of continuous turbulence, seeded from ``seed``."""
    turbulence_model: Literal["dryden", "von_karman"] = "dryden"
    cueing: str = "none"
    """Motion-cueing algorithm of the platform (classical, optimal, mpc, neutral); "none": no platform."""
    platform: str = "moog"
    """Motion platform preset (:func:`simulator.cueing_stage.platform_geometry`)."""
    cueing_rate_hz: float = 60.0
    """Cueing (platform command) rate, Hz; run every round(rate_hz / cueing_rate_hz) ticks."""
    cueing_parameters: dict[str, Any] = field(default_factory=dict)
    """Fields of ``cueing``'s parameter dataclass replaced (:func:`cueing.washout.make_algorithm`, SI,
    vectors as lists); empty: its defaults. A live switch back to ``cueing`` flies them again, a switch
    to another algorithm its defaults."""
    autopilot: tuple[messages.AutopilotRequest, ...] = ()
    """Autopilot requests applied, in order, at the start of the run (and again on reset)."""
    autopilot_law: str = "flightloop"
    """The control law the autopilot flies: "flightloop" (designed from the model) or the aircraft's own."""
    runway: Runway = field(default_factory=Runway)
    """The runway of the run (ground, view, approach autopilot)."""
    wind: tuple[WindComponent, ...] = ()
    """More wind (shear profiles, 1 − cos gusts: :mod:`simulator.wind`), added to ``wind_ned_mps``."""
    start: TrimResult | None = None
    """Airframe state and controls of tick 0 and of every reset (a scenario's, :mod:`simulator.scenario`);
    None: trimmed straight and level at ``altitude_m`` and ``tas_mps``, heading north over the origin.
    With ``start_air_relative`` it is a still-air trim (what the autopilot and pilot models linearise
    about) and the run adds the mean wind to it; otherwise its velocity is relative to the Earth."""
    start_air_relative: bool = True
    """The start's velocity is relative to the air (a trim in flight): the run flies it with the mean
    wind of t = 0 added (the same motion relative to the air, exact for a uniform steady wind); False:
    relative to the Earth (an explicit state, at rest on the ground)."""
    origin_lat_lon_deg: tuple[float, float] = (0.0, 0.0)
    """Geodetic latitude and longitude (deg) of the flat-Earth NED origin (on the ground, h = 0 m)."""
    scenario: str = ""
    """The scenario file the run comes from ("": none); in RunInfo, so the recorder attaches it."""
    earth: Literal["flat", "wgs84"] = "flat"
    """The Earth the airframe flies: flat, or the rotating WGS-84 ellipsoid with J2 gravity
    (:mod:`simulator.round_earth`; ``start`` is then its local state over the origin)."""
    autopilot_schedule: tuple[tuple[float, messages.AutopilotRequest], ...] = ()
    """Autopilot requests applied when sim time reaches their time (s), in order, after ``autopilot``."""
    integrator: Literal["rk4", "ab2"] = "rk4"
    """The airframe's integrator (:mod:`simulator.integrators`): RK4, or AB2 with one rate evaluation a
    step (flat Earth only); checked by :class:`simulator.flight.Flight`."""
    control_delay_s: float = 0.0
    """Added time delay of the pilot's controls, s, 0-1 (:mod:`simulator.control_delay`: whole ticks)."""
    sp_damping_scale: float = 1.0
    """The short period's damping ratio times this, at its natural frequency, by α and q fed back to the
    elevator about the start's trim (:mod:`simulator.variable_stability`); 1: the bare aircraft."""
    flap_deg: float = 0.0
    """The flaps' deflection the run flies at, deg (:func:`simulator.flaps.configured`; 0: up)."""


@dataclass(frozen=True)
class RunSummary:
    """How a run went, for the command line."""

    ticks: int
    sim_time_s: float
    wall_time_s: float
    end_reason: str
    overruns: int
    slips: int
    rejected_messages: int


class PilotInbox:
    """Holds the latest valid pilot input received from the bus; counts and remembers rejects."""

    def __init__(self) -> None:
        self.latest: PilotInput | None = None
        self.received_s = -math.inf
        """When ``latest`` came (``time.monotonic``, s)."""
        self.rejected = 0
        self.last_error = ""

    def on_sample(self, sample: zenoh.Sample) -> None:
        """Zenoh callback: validate and keep the input, or count the reject (never raises)."""
        try:
            self.latest = messages.decode(sample.payload.to_bytes(), PilotInput)
            self.received_s = time.monotonic()
        except (msgspec.ValidationError, msgspec.DecodeError) as error:
            self.rejected += 1
            self.last_error = f"bad pilot input on {sample.key_expr}: {error}"


def controls_from_pilot(
    model: AircraftModel, trim: Controls, pilot: PilotInput | None, flap_rad: float | None = None
) -> Controls:
    """Controls for a pilot input: normalised stick and pedal deflections added to the trim.

    Aft stick (+stick_pitch) gives trailing-edge-up elevator (negative), right stick negative aileron,
    right pedal negative rudder; full deflection is the surface limit. The airframe clamps the sum.
    The wheel brakes are the pilot's as they are; the flaps at ``flap_rad`` (rad; None: the model's
    own), their position this tick (:meth:`simulator.flight.Flight.flap_position`).
    """
    if pilot is None:
        return trim if flap_rad == trim.flap_rad else msgspec.structs.replace(trim, flap_rad=flap_rad)
    return Controls(
        elevator_rad=trim.elevator_rad - pilot.stick_pitch * model.elevator_max_rad,
        aileron_rad=trim.aileron_rad - pilot.stick_roll * model.aileron_max_rad,
        rudder_rad=trim.rudder_rad - pilot.pedal * model.rudder_max_rad,
        throttle=trim.throttle if pilot.throttle is None else pilot.throttle,
        brake=pilot.brake,
        flap_rad=flap_rad,
    )


def touchdown_text(leg: str, state: State, runway: Runway) -> str:
    """A touchdown Event's text: the first wheel on the ground, and the State of the tick before it
    (sink rate, where on the runway, speeds and attitude)."""
    along_m, right_m = runway.along_across_m(state.position_ned_m)
    phi, theta, psi = state.euler_rad
    nose_right_deg = math.degrees(math.remainder(psi - runway.heading_rad, 2 * math.pi))
    return (
        f"{leg} at {state.v_ned_mps[2]:.2f} m/s sink, {along_m:.0f} m past the threshold of {runway.name}, "
        f"{_side(right_m, 'm')} of the centre line, {math.hypot(*state.v_ned_mps[:2]):.1f} m/s ground "
        f"speed, {state.tas_mps:.1f} m/s TAS, pitch {math.degrees(theta):.1f} deg, bank "
        f"{math.degrees(phi):.1f} deg, nose {_side(nose_right_deg, 'deg')} of the runway heading"
    )


def _side(right: float, unit: str) -> str:
    """A signed offset (+ right) as "1.0 m right" or "1.0 m left"."""
    return f"{abs(right):.1f} {unit} {'left' if right < 0 else 'right'}"


def _short_period(config: SimConfig, flight: Flight) -> ShortPeriodFeedback | None:
    """The run's variable-stability feedback (``config.sp_damping_scale``), None for the bare aircraft."""
    if config.sp_damping_scale == 1.0:
        return None
    return short_period_feedback(flight.model, flight.trim, config.sp_damping_scale)


def _pilot_source(config: SimConfig, flight: Flight) -> object | None:
    """The run's pilot script (:mod:`simulator.pilot_source`) for ``config`` on ``flight``, or None."""
    if config.pilot is None:
        return None
    from simulator.pilot_source import pilot_source

    to_controls = partial(controls_from_pilot, flight.model, flight.trim.controls)
    motion = None
    if config.cueing != "none":  # what a multimodal pilot feels: the run's cueing stage
        from simulator.synthetic_pilot import sim_motion

        every = cueing_every_ticks(flight.dt_ns, config.cueing_rate_hz)
        motion = sim_motion(config.cueing, config.platform, every * flight.dt_s, config.cueing_parameters)
    args = (config.pilot, flight.model, flight.trim, to_controls, flight.dt_s, config.seed, motion)
    wind = flight.wind.velocity_ned_mps(0.0, -float(flight.trim.state[2]))  # at the trim's height
    return pilot_source(*args, config.runway, flight.turbulence, wind)


def state_message(
    model: AircraftModel,
    x: tuple[float, ...],
    controls: Controls,
    tick: int,
    dt_ns: int,
    air: airframe.AirMotion | None = None,
    origin_lat_lon_deg: tuple[float, float] = (0.0, 0.0),
) -> State:
    """The State message of airframe state ``x`` at ``tick`` with the ``controls`` applied, in the
    air's motion ``air`` (air data relative to the air), over the flat-Earth origin at
    ``origin_lat_lon_deg`` (geodetic latitude and longitude, deg)."""
    out = airframe.outputs(model, x, controls, air)
    lat_deg, lon_deg = flat_earth_geodetic_deg(x[0], x[1], origin_lat_lon_deg)
    return State(
        t_ns=tick * dt_ns,
        seq=tick,
        aircraft=model.key,
        position_ned_m=out.position_ned_m,
        lat_deg=lat_deg,
        lon_deg=lon_deg,
        h_msl_m=out.h_m,
        v_ned_mps=out.v_ned_mps,
        v_body_mps=out.v_body_mps,
        q_body_to_ned=out.q_body_to_ned,
        euler_rad=out.euler_rad,
        omega_body_radps=out.omega_body_radps,
        specific_force_body_mps2=out.specific_force_body_mps2,
        force_aero_body_n=out.force_aero_body_n,
        moment_aero_body_nm=out.moment_aero_body_nm,
        force_propulsion_body_n=out.force_propulsion_body_n,
        moment_propulsion_body_nm=out.moment_propulsion_body_nm,
        alpha_rad=out.alpha_rad,
        beta_rad=out.beta_rad,
        tas_mps=out.tas_mps,
        eas_mps=out.eas_mps,
        cas_mps=out.cas_mps,
        mach=out.mach,
        qbar_pa=out.qbar_pa,
        controls=controls,
    )


class RunControl:
    """Run-control commands from the bus (pause, resume, status, reset), applied by the loop.

    The queryable callbacks run in Zenoh's threads and only set flags; the loop acts on them at the
    start of its next tick, so the airframe is only ever touched by the loop's thread.
    """

    def __init__(self, dt_ns: int) -> None:
        self.dt_ns = dt_ns
        self.paused = False
        self.reset_requested = False
        self.tick = 0
        """The loop's current tick, kept up to date by the loop for status replies."""

    def _status(self) -> CommandReply:
        return CommandReply(ok=True, t_s=self.tick * self.dt_ns / 1e9, paused=self.paused)

    def _pause(self) -> CommandReply:
        self.paused = True
        return self._status()

    def _resume(self) -> CommandReply:
        self.paused = False
        return self._status()

    def _reset(self) -> CommandReply:
        self.reset_requested = True
        return self._status()

    def handlers(self) -> dict[str, CommandHandler]:
        """The commands the sim answers, for :func:`simulator.bus.serve_commands`."""
        return {
            "pause": lambda _request: self._pause(),
            "resume": lambda _request: self._resume(),
            "status": lambda _request: self._status(),
            "reset": lambda _request: self._reset(),
        }


@dataclass(frozen=True)
class _Loaded:
    """A configuration a ``load`` command asked for, built and checked in Zenoh's thread, flown by the
    loop from its next tick: the run's new config, its Flight, its control law, its pilot source, its
    variable-stability feedback."""

    config: SimConfig
    flight: Flight
    law: object
    pilot_source: object | None
    description: str
    short_period: ShortPeriodFeedback | None


class SimNode:
    """The airframe, its trim and its publishers on one run of the bus.

    While paused, sim time stands still: no State is published, LoopStats go on at their wall-time
    rate with ``paused`` set. A reset puts the airframe back at its trim and forgets the pilot's last
    input; sim time goes on counting (logs never go back in time) and an Event says when it happened.
    """

    def __init__(self, config: SimConfig, session: zenoh.Session) -> None:
        self.config = config
        self.flight = Flight(config)
        self.model, self.dt_ns, self.trim = self.flight.model, self.flight.dt_ns, self.flight.trim
        self.turbulence = self.flight.turbulence
        self.inbox = PilotInbox()
        self._human_lost = False
        self.control_delay = ControlDelay(control_delay_ticks(config.control_delay_s, self.dt_ns))
        self.short_period = _short_period(config, self.flight)
        self.pilot_source = _pilot_source(config, self.flight)
        self._script_switched_turbulence = False
        self._timeline_tick = 0
        """The tick the script's timeline started at (the run's start or its last reset)."""
        run = config.run
        congestion = zenoh.CongestionControl.BLOCK if config.mode == "fast" else zenoh.CongestionControl.DROP
        self._state_pub = session.declare_publisher(key(run, "state"), congestion_control=congestion)
        self._loop_pub = session.declare_publisher(key(run, "loop"))
        lossless = zenoh.CongestionControl.BLOCK
        self._event_pub = session.declare_publisher(key(run, "events"), congestion_control=lossless)
        self._run_pub = session.declare_publisher(key(run, "run"), congestion_control=lossless)
        self._pilot_sub = session.declare_subscriber(key(run, "pilot"), self.inbox.on_sample)
        self.control = RunControl(self.dt_ns)
        self.cueing = None
        if config.cueing != "none":
            every = cueing_every_ticks(self.dt_ns, config.cueing_rate_hz)
            stage_args = (config.cueing, config.platform, self.dt_ns, every, session, run, self._event)
            self.cueing = CueingStage(
                *stage_args, lossless=config.mode == "fast", parameters=config.cueing_parameters
            )
        self.autopilot = AutopilotStage(
            config.autopilot_law, self.model, self.trim, self.dt_ns, config.runway, session, run, self._event,
            lossless=config.mode == "fast",
        )  # fmt: skip
        self.autopilot.queue(config.autopilot, "configuration")  # builds the law (its design) now if any
        self.autopilot.schedule(config.autopilot_schedule)
        if self.pilot_source is not None and any(
            isinstance(action, AutopilotRequest) for action in self.pilot_source.plan.actions
        ):
            self.autopilot.build()  # designed now, not at the tick of the script's first request
        handlers = {
            **self.control.handlers(),
            "autopilot": self.autopilot.handle_request,
            "cueing": cueing_handler(self.cueing),
            "turbulence": lambda request: self.turbulence.handler()(request),  # the present switch's
            "load": self._load,
        }
        self._commands = serve_commands(session, run, handlers)
        self._event_seq = 0
        self._loop_seq = 0
        self._run_seq = 0
        self._pending_load: _Loaded | None = None
        self._load_lock = threading.Lock()

    def _load(self, request: messages.LoadRequest | None) -> CommandReply:
        """The ``load`` command (Zenoh's thread): build and check the asked-for configuration — its
        trim, its control law's design, its pilot script — and hand it to the loop for its next tick."""
        if request is None or bool(request.aircraft) == bool(request.scenario):
            raise ValueError('give exactly one of {"aircraft": KEY} or {"scenario": NAME_OR_PATH}')
        keep = {
            "run": self.config.run, "rate_hz": self.config.rate_hz, "mode": self.config.mode,
            "duration_s": self.config.duration_s, "stats_rate_hz": self.config.stats_rate_hz,
            "cueing": self.config.cueing, "platform": self.config.platform,
            "cueing_rate_hz": self.config.cueing_rate_hz, "cueing_parameters": self.config.cueing_parameters,
        }  # fmt: skip
        if request.scenario:
            from simulator.scenario import load_scenario

            config = replace(load_scenario(request.scenario).config, **keep)
            description = f"scenario {request.scenario}"
        else:
            degraded = {  # the run's, as its seed: a scenario brings its own
                "control_delay_s": self.config.control_delay_s,
                "sp_damping_scale": self.config.sp_damping_scale,
            }
            config = SimConfig(aircraft=request.aircraft, seed=self.config.seed, **degraded, **keep)
            description = f"aircraft {request.aircraft}"
        flight = Flight(config)
        law = law_factory(config.autopilot_law)(flight.model, flight.trim, flight.dt_s, config.runway)
        loaded = _Loaded(
            config, flight, law, _pilot_source(config, flight), description, _short_period(config, flight)
        )
        with self._load_lock:
            self._pending_load = loaded
        return CommandReply(ok=True, t_s=self.control.tick * self.dt_ns / 1e9, loaded=description)

    def _take_load(self) -> _Loaded | None:
        if self._pending_load is None:
            return None
        with self._load_lock:
            loaded, self._pending_load = self._pending_load, None
        return loaded

    def _apply_load(self, loaded: _Loaded, tick: int) -> None:
        """Fly ``loaded`` from ``tick`` on (loop thread): the node's configuration, airframe, air,
        pilot script and control law replaced; a new RunInfo and an Event say so."""
        config, flight = loaded.config, loaded.flight
        if self.pilot_source is not None:
            self.pilot_source.close()
        self.config, self.flight = config, flight
        self.model, self.trim, self.turbulence = flight.model, flight.trim, flight.turbulence
        self.pilot_source, self._timeline_tick, self._script_switched_turbulence = (
            loaded.pilot_source,
            tick,
            False,
        )
        self.inbox.latest = None
        self.control_delay = ControlDelay(control_delay_ticks(config.control_delay_s, flight.dt_ns))
        self.short_period = loaded.short_period
        args = (flight.model, flight.trim, flight.dt_s, config.runway)
        self.autopilot.rebind(config.autopilot_law, loaded.law, args, tick)
        self.autopilot.queue(config.autopilot, "configuration")
        self.autopilot.schedule(config.autopilot_schedule, from_tick=tick)
        self._event(tick, "loaded", f"{loaded.description}: {flight.model.name}")

    def _publish_run_info(self, tick: int, x: tuple[float, ...], tas_mps: float) -> None:
        """RunInfo of what flies from ``tick`` (the run's start, or a ``load``)."""
        config, condition = self.config, self.trim.condition  # the trim as asked for: resim re-trims it
        info = RunInfo(
            t_ns=tick * self.dt_ns, seq=self._run_seq, aircraft=self.model.key, rate_hz=1e9 / self.dt_ns,
            dt_ns=self.dt_ns, mode=config.mode, seed=config.seed, version=flightloop_version(),
            start_wall_ns=time.time_ns(),
            trim_altitude_m=-x[2] if condition is None else condition.altitude_m,
            trim_tas_mps=tas_mps if condition is None else condition.tas_mps,
            scenario=config.scenario, earth=config.earth, wind_ned_mps=tuple(config.wind_ned_mps),
            turbulence=config.turbulence, turbulence_model=config.turbulence_model,
            integrator=config.integrator, cueing=config.cueing, cueing_parameters=config.cueing_parameters,
            control_delay_s=self.control_delay.ticks * self.dt_ns / 1e9,
            sp_damping_scale=config.sp_damping_scale, flap_deg=config.flap_deg,
        )  # fmt: skip
        self._run_pub.put(messages.encode(info))
        self._run_seq += 1

    def _event(self, tick: int, kind: str, text: str = "") -> None:
        event = Event(t_ns=tick * self.dt_ns, seq=self._event_seq, kind=kind, text=text)
        self._event_pub.put(messages.encode(event))
        self._event_seq += 1
        if self.pilot_source is not None:  # the script's on_event triggers
            self.pilot_source.saw_event(kind)

    def _human_input(self, tick: int) -> PilotInput | None:
        """The bus's latest pilot input, or None once it is older than ``HUMAN_INPUT_TIMEOUT_S`` in a
        real-time run (fast runs keep it: their wall time is not the pilot's); an Event says when the
        input was lost and when it came back."""
        human = self.inbox.latest
        if human is None or self.config.mode == "fast":
            return human
        lost = time.monotonic() - self.inbox.received_s > HUMAN_INPUT_TIMEOUT_S
        if lost != self._human_lost:
            self._human_lost = lost
            if lost:
                text = f"no input from {human.source!r} for {HUMAN_INPUT_TIMEOUT_S:g} s: flying without it"
                self._event(tick, "pilot_input_lost", f"{text} (the trim, the script or the autopilot)")
            else:
                self._event(tick, "pilot_input_resumed", f"pilot input from {human.source!r} again")
        return None if lost else human

    def _pilot_input(self, tick: int, last_state: State | None, tas_mps: float) -> PilotInput | None:
        """The tick's pilot input: the script's, unless a human on the bus deflects an axis beyond
        ``HUMAN_OVERRIDE_DEFLECTION``; the bus input alone when there is no script. A script with only
        disturbance inputs (a tracking task) leaves the flying to the human whenever the bus has input.
        The script's disturbances add to a human's input too (clipped to −1..1). The script's timeline
        runs on while a human flies, and its actions due at the tick are applied (module doc;
        ``tas_mps``: the last tick's true airspeed, m/s, that a gust's length is flown at)."""
        human = self._human_input(tick)
        if self.pilot_source is None:
            return human
        t_script_s = (tick - self._timeline_tick) * self.dt_ns * 1e-9
        felt = None if self.cueing is None else self.cueing.platform_omega_radps
        scripted, actions = self.pilot_source.pilot_input(t_script_s, last_state, felt)
        for action in actions:
            self._apply_action(tick, action, tas_mps)
        if human is None:  # (a disturbance-only script's forcing then acts on the trim)
            return scripted
        deflection = max(abs(human.stick_pitch), abs(human.stick_roll), abs(human.pedal))
        if self.pilot_source.flies and deflection <= HUMAN_OVERRIDE_DEFLECTION:
            return scripted
        if not any(self.pilot_source.disturbance):  # no forcing this tick: the human's input as it came
            return human
        forcing = zip(DISTURBANCE_AXES, self.pilot_source.disturbance, strict=True)
        return msgspec.structs.replace(
            human, **{a: min(1.0, max(-1.0, getattr(human, a) + f)) for a, f in forcing}
        )

    def _apply_action(self, tick: int, action: Action, tas_mps: float) -> None:
        """Apply one of the script's actions at ``tick``, before the tick's air."""
        if isinstance(action, AutopilotRequest):
            self.autopilot.queue((action,), "pilot script", refusal_ends_run=False)
        elif isinstance(action, TurbulenceRequest):
            self.turbulence.handler()(action)
            self._switch_turbulence(tick)
            self._script_switched_turbulence = True
        else:
            gust = action.at(tick * self.dt_ns * 1e-9, tas_mps)  # the wind's time is the run's
            self.flight.add_wind(gust)
            north, east, down = gust.amplitude_ned_mps
            shape = "held" if gust.hold else "and back"
            self._event(
                tick,
                "gust",
                f"1 - cos gust ({north:g}, {east:g}, {down:g}) m/s NED over {gust.rise_s:.6g} s, {shape}",
            )

    def _switch_turbulence(self, tick: int) -> None:
        """Swap in a requested turbulence generator at ``tick`` (seeded from the run's seed and the tick),
        and have the pilot script's synthetic pilots fly on in the new air; a design for air they have
        none for is made at once in a fast run, in the background in real time
        (:meth:`simulator.pilot_source.ScriptedPilotSource.fly_in`, :meth:`_take_pilot_designs`)."""
        if (switched := self.turbulence.apply(tick)) is not None:
            source = self.pilot_source
            if source is not None and (note := source.fly_in(self.turbulence.config, self._background)):
                switched += f"; {note}"
            self._event(tick, "turbulence", switched)

    @property
    def _background(self) -> bool:
        """Whether a pilot's design is made in a child process (real time) rather than in the loop."""
        return self.config.mode != "fast"

    def _take_pilot_designs(self, tick: int) -> None:
        """Have the pilots fly what a background design job has made, once it is in (Event
        ``pilot_design``); asks without blocking, every tick."""
        if self.pilot_source is not None and (made := self.pilot_source.designs_made()):
            self._event(tick, "pilot_design", made)

    def _cueing_switched(self, tick: int) -> None:
        """After a live cueing switch at ``tick``, the pilot script's multimodal pilots relearn the
        platform's motion (at once in a fast run, in the background in real time; Event
        ``pilot_design``, then again when it is in)."""
        if self.pilot_source is None or (switched := self.cueing.take_switched()) is None:
            return
        algorithm, parameters = switched
        period_s = self.cueing.period_ns * 1e-9
        cueing = (algorithm, self.config.platform, period_s, parameters)
        if note := self.pilot_source.feel(cueing, self.turbulence.config, self._background):
            self._event(tick, "pilot_design", note)

    def _publish_loop_stats(self, pacer: Pacer, tick: int) -> None:
        figures = pacer.window_summary(tick)
        stats = LoopStats(
            t_ns=tick * self.dt_ns,
            seq=self._loop_seq,
            mode=self.config.mode,
            rate_hz=1e9 / self.dt_ns,
            ticks=tick,
            rejected_messages_total=self.inbox.rejected,
            paused=self.control.paused,
            **figures,
            **(self.cueing.window_figures() if self.cueing is not None else {}),
        )
        self._loop_pub.put(messages.encode(stats))
        self._loop_seq += 1

    def _wait_paused(self, stop: threading.Event, pacer: Pacer, tick: int, stats_every: int) -> None:
        """Sit out a pause: LoopStats at their wall-time rate until resumed or stopped; then re-anchor."""
        self._event(tick, "paused")
        period_s = stats_every * self.dt_ns / 1e9
        while self.control.paused and not stop.wait(period_s):
            self._publish_loop_stats(pacer, tick)
        pacer.start(tick)
        self._event(tick, "resumed")

    def run(self, stop: threading.Event) -> RunSummary:
        """Fly until ``stop`` is set or the configured duration is flown; publish the run's end."""
        config, model, dt_ns = self.config, self.model, self.dt_ns
        dt_s = dt_ns * 1e-9
        last_tick = None if config.duration_s is None else round(config.duration_s * 1e9 / dt_ns)
        stats_every = max(1, round(1e9 / config.stats_rate_hz / dt_ns))
        flight = self.flight
        x, trim_controls = flight.initial_state(), self.trim.controls
        tas_mps = flight.start_tas_mps(x, trim_controls)
        self._publish_run_info(0, x, tas_mps)
        self._event(0, messages.RUN_STARTED, f"{describe(model)} at {config.rate_hz:g} Hz, {config.mode}")
        pacer = Pacer(dt_ns=dt_ns, mode=config.mode)
        frozen_reason = ""
        reported_rejects = 0
        next_reject_report = 0.0
        end_reason = "stopped"
        tick = 0
        state = None
        message, origin = flight.state_message, config.origin_lat_lon_deg
        pacer.start()
        wall_start = time.perf_counter()
        while True:
            if last_tick is not None and tick >= last_tick:
                end_reason = f"flew {config.duration_s:g} s"
                break
            if stop.is_set():
                end_reason = "stopped on request"
                break
            if self.control.reset_requested:
                self.control.reset_requested = False
                x, frozen_reason, self.inbox.latest, state = flight.initial_state(), "", None, None
                flight.reset_flaps()
                self.control_delay.reset()
                if self.pilot_source is not None:
                    self.pilot_source.reset()
                    self._timeline_tick = tick
                    self.flight.reset_wind()
                if self._script_switched_turbulence:  # the timeline starts again in the configured air
                    self._script_switched_turbulence = False
                    self.turbulence.handler()(TurbulenceRequest(config.turbulence, config.turbulence_model))
                self._event(tick, "reset", "airframe back at its start; pilot input forgotten")
                self.autopilot.reset(tick)
                self.autopilot.queue(config.autopilot, "configuration, after a reset")
            if (loaded := self._take_load()) is not None:
                self._apply_load(loaded, tick)
                config, model, flight, trim_controls = (
                    self.config,
                    self.model,
                    self.flight,
                    self.trim.controls,
                )
                message, origin = flight.state_message, config.origin_lat_lon_deg
                x, frozen_reason, state = flight.initial_state(), "", None
                tas_mps = flight.start_tas_mps(x, trim_controls)
                self._publish_run_info(tick, x, tas_mps)
            if self.control.paused:
                self._wait_paused(stop, pacer, tick, stats_every)
                continue
            self._switch_turbulence(tick)
            self._take_pilot_designs(tick)
            pacer.begin(tick)
            pilot_input = self.control_delay.delayed(self._pilot_input(tick, state, tas_mps))
            flap_rad = flight.flap_position(None if pilot_input is None else pilot_input.flaps_deg)
            controls = controls_from_pilot(model, trim_controls, pilot_input, flap_rad)
            air_start = time.perf_counter_ns()
            air = flight.air(tick * dt_s, x, tas_mps)
            air_ns = time.perf_counter_ns() - air_start
            state = message(model, x, controls, tick, dt_ns, air, origin)
            flown = controls
            if self.autopilot.law is not None:  # the autopilot flies from the tick's State
                flown = self.autopilot.on_tick(tick, state, pilot_input, controls)
            if self.short_period is not None:  # the variable-stability feedback: part of the aircraft
                flown = self.short_period.apply(flown, state)  # α and q do not depend on the controls
            if flown is not controls:  # the State published carries the controls applied
                controls = flown
                state = message(model, x, controls, tick, dt_ns, air, origin)
            tas_mps = state.tas_mps
            physics_start = time.perf_counter_ns() - air_ns  # the air's motion counts as physics
            if not frozen_reason:
                x_before = x
                x, frozen_reason = flight.advance(x, controls, air)
                if frozen_reason:
                    self._event(tick, "airframe_frozen", frozen_reason)
                elif leg := touchdown_leg(model.gear, x_before, x):
                    self._event(tick + 1, "touchdown", touchdown_text(leg.name, state, config.runway))
            physics_ns = time.perf_counter_ns() - physics_start
            self._state_pub.put(messages.encode(state))
            if self.cueing is not None:
                self.cueing.on_tick(tick, state)
                self._cueing_switched(tick)
            pacer.end(physics_ns)
            tick += 1
            self.control.tick = tick
            if tick % stats_every == 0:
                self._publish_loop_stats(pacer, tick)
                if self.inbox.rejected != reported_rejects and time.monotonic() >= next_reject_report:
                    reported_rejects = self.inbox.rejected
                    next_reject_report = time.monotonic() + BAD_MESSAGE_REPORT_INTERVAL_S
                    self._event(tick, "bad_message", f"{reported_rejects} rejected: {self.inbox.last_error}")
        wall = time.perf_counter() - wall_start
        if self.pilot_source is not None:  # designs still being made are not waited for
            self.pilot_source.close()
        if self.cueing is not None:  # the motion platform home, at rest in neutral, before the run ends
            self.cueing.finish(tick, end_reason, paced=config.mode != "fast")
        self._publish_loop_stats(pacer, tick)
        self._event(tick, messages.RUN_ENDED, end_reason)
        return RunSummary(
            ticks=tick,
            sim_time_s=tick * dt_s,
            wall_time_s=wall,
            end_reason=end_reason,
            overruns=pacer.figures.overruns_total,
            slips=pacer.figures.slips_total,
            rejected_messages=self.inbox.rejected,
        )

    def close(self) -> None:
        """Undeclare the node's publishers and subscriber."""
        for entity in (self._pilot_sub, self._state_pub, self._loop_pub, self._event_pub, self._run_pub):
            entity.undeclare()
        for queryable in self._commands:
            queryable.undeclare()
        if self.cueing is not None:
            self.cueing.close()
        self.autopilot.close()
