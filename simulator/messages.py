"""Every message on the flightloop bus, defined once.

Each message is a ``msgspec.Struct``. The JSON bytes that go on the bus are the bytes that go into
the MCAP log; the JSON Schema written into the log (and anything the web page needs) is generated
from these classes by :func:`json_schema`, never written by hand.

Conventions (see DESIGN.md): SI units; local-level NED and body FRD frames; attitude as the unit
quaternion (w, x, y, z) that rotates body-frame vectors into NED, ``v_ned = R(q) v_body``; Euler
angles (roll phi, pitch theta, yaw psi; z-y-x order) are derived, for display. Sim time is an integer
count of nanoseconds, ``t_ns = tick * dt_ns`` exactly; ``seq`` counts messages per topic from 0.

Messages received from the bus are validated on decode (types, lengths, ranges; JSON has no NaN),
so a malformed message raises :class:`msgspec.ValidationError` or :class:`msgspec.DecodeError`
naming the bad field, and is never half-applied.

Schema versions: every bus message type has a ``schema_version`` (a class attribute, 1 unless the
class says otherwise), written into the JSON Schema in the log (:data:`SCHEMA_VERSION_KEY`). A change
that an older log still decodes under (a new field with a default) keeps the version; any other (a new
required field, a field removed, renamed or retyped) adds one, and :mod:`recordings.upgrade` gets the
function that upgrades the previous version's messages, so older logs are read as current messages.
"""

from __future__ import annotations

from typing import Annotated, Any, ClassVar, Final, Literal, TypeVar

import msgspec

Vec3 = tuple[float, float, float]
STILL_AIR: Final[Vec3] = (0.0, 0.0, 0.0)
Quat = tuple[float, float, float, float]

UnitInterval = Annotated[float, msgspec.Meta(ge=0.0, le=1.0)]
Normalised = Annotated[float, msgspec.Meta(ge=-1.0, le=1.0)]


class Message(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """Base of every bus message: sim time and a per-topic sequence number."""

    schema_version: ClassVar[int] = 1
    """Version of the message type's schema (see the module doc); not a field."""

    t_ns: Annotated[int, msgspec.Meta(ge=0, description="sim time, ns (tick * dt_ns)")]
    seq: Annotated[int, msgspec.Meta(ge=0, description="per-topic sequence number")]


class Controls(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """Effector positions applied to the airframe.

    Surface signs follow the textbook convention: positive elevator is trailing edge down (nose-down
    moment), positive aileron rolls left (right aileron trailing edge down), positive rudder is
    trailing edge left (nose-left moment).
    """

    elevator_rad: float
    aileron_rad: float
    rudder_rad: float
    throttle: Annotated[float, msgspec.Meta(ge=0.0, le=1.0, description="power lever, 0..1")]
    brake: Annotated[float, msgspec.Meta(ge=0.0, le=1.0, description="wheel brakes, 0..1")] = 0.0
    flap_rad: float | None = None
    """Trailing-edge flaps' position, rad (trailing edge down); None: where the aircraft model has them
    (its run's configuration; :mod:`simulator.flaps`). The sim gives their position each tick."""


class State(Message, frozen=True):
    """The airframe's state, air data and forces at one tick (flat Earth, NED origin on the ground).

    Position: local NED of the run's origin and geodetic latitude and longitude (deg; on flat Earth
    from the origin's by :func:`simulator.earth.flat_earth_geodetic_deg`); ``h_msl_m`` is the height
    above mean sea level (the ground is at 0). Velocities are relative to the Earth; Euler angles
    relative to local level; ``omega_body_radps`` are the body rates relative to inertial space (on
    the flat, non-rotating Earth these equal the rates relative to the Earth). Air data (α, β, TAS,
    EAS, CAS, Mach, q̄) are relative to the air (wind and turbulence included). Forces and moments are
    body axes about the CG: aerodynamic and propulsive apart; ``specific_force_body_mps2`` is their sum
    with the landing gear's, over the mass. A force or moment is None (JSON null) where it was not
    recorded: a State read from a log of schema version 1.

    Schema versions: 1 had no lat/lon, EAS, CAS, forces or moments; 2 (commit 6fdd4ce) added them.
    """

    schema_version: ClassVar[int] = 2
    aircraft: str
    position_ned_m: Vec3
    lat_deg: Annotated[float, msgspec.Meta(description="geodetic latitude, deg")]
    lon_deg: Annotated[float, msgspec.Meta(description="geodetic longitude, deg (east positive)")]
    h_msl_m: float
    v_ned_mps: Vec3
    v_body_mps: Vec3
    q_body_to_ned: Quat
    euler_rad: Vec3
    omega_body_radps: Vec3
    specific_force_body_mps2: Vec3
    force_aero_body_n: Vec3 | None
    moment_aero_body_nm: Vec3 | None
    force_propulsion_body_n: Vec3 | None
    moment_propulsion_body_nm: Vec3 | None
    alpha_rad: float
    beta_rad: float
    tas_mps: float
    eas_mps: float
    cas_mps: float
    mach: float
    qbar_pa: float
    controls: Controls


class PilotInput(Message, frozen=True):
    """A pilot's inceptors, sent to the sim (human in the browser, scripted or synthetic pilot).

    Normalised deflections add to the trim: +1 stick_pitch is full aft stick (nose up), +1 stick_roll
    is full right stick (roll right), +1 pedal is full right pedal (nose right). ``throttle`` is the
    absolute power lever position; ``None`` keeps the trim throttle; ``brake`` the wheel brakes;
    ``flaps_deg`` the flap lever. ``t_ns`` is the sender's clock.
    """

    stick_pitch: Normalised = 0.0
    stick_roll: Normalised = 0.0
    pedal: Normalised = 0.0
    throttle: UnitInterval | None = None
    source: Annotated[str, msgspec.Meta(max_length=64)] = "unknown"
    brake: UnitInterval = 0.0
    """Wheel brakes (toe brakes, both wheels), 0 released .. 1 full."""
    flaps_deg: Annotated[float, msgspec.Meta(ge=0.0, le=90.0)] | None = None
    """The flap lever, deg of flap (the aircraft's range limits it: 0-30 on the C172); None leaves it
    where it is. The flaps follow it at their own speed (:meth:`simulator.flaps.Flaps.moved`)."""


class LoopStats(Message, frozen=True):
    """The fixed-rate loop's figures over the window since the previous LoopStats message.

    ``step`` is a tick's whole work (controls, state message, airframe step, publishing); ``physics``
    the airframe step alone. ``lateness`` is how far after its deadline a tick started (the loop's
    jitter); an ``overrun`` is a tick that ended after the next tick's deadline; a ``slip`` is a stall
    longer than the catch-up budget, after which the schedule is re-anchored and the lost wall time
    counted (sim time stays exact). ``realtime_factor`` is sim time over wall time in the window.
    ``paused``: the run is paused (no ticks; these figures go on at their wall-time rate).
    """

    mode: Literal["realtime", "fast"]
    rate_hz: float
    ticks: int
    window_ticks: int
    step_mean_us: float
    step_max_us: float
    physics_mean_us: float
    lateness_mean_us: float
    lateness_max_us: float
    overruns: int
    overruns_total: int
    slips_total: int
    slipped_s_total: float
    realtime_factor: float
    rejected_messages_total: int
    paused: bool = False
    cueing_mean_us: float = 0.0
    """Mean wall time of a cueing step (washout + safety stage + kinematics + publishing) in the
    window, µs; 0 without a motion platform. Included in ``step``, not in ``physics``."""
    cueing_max_us: float = 0.0
    """Longest cueing step in the window (the MPC's worst-case solve shows here), µs."""


class RunInfo(Message, frozen=True):
    """What a run is: published once by the sim when the run starts, before its first State."""

    aircraft: Annotated[str, msgspec.Meta(description="aircraft key in the library, e.g. navion")]
    rate_hz: float
    dt_ns: int
    mode: Literal["realtime", "fast"]
    seed: int
    version: str
    start_wall_ns: Annotated[int, msgspec.Meta(description="wall clock (Unix time, ns) at tick 0")]
    trim_altitude_m: float
    trim_tas_mps: float
    scenario: Annotated[str, msgspec.Meta(description="scenario file of the run (path; empty: none)")] = ""
    earth: Annotated[str, msgspec.Meta(description="Earth model flown: flat or wgs84")] = "flat"
    wind_ned_mps: Annotated[Vec3, msgspec.Meta(description="steady wind (fly --wind), NED, m/s")] = STILL_AIR
    turbulence: Annotated[str, msgspec.Meta(description="turbulence severity at the start")] = "none"
    turbulence_model: Annotated[str, msgspec.Meta(description="dryden or von_karman")] = "dryden"
    integrator: Annotated[str, msgspec.Meta(description="airframe integrator: rk4 or ab2")] = "rk4"
    cueing: Annotated[
        str, msgspec.Meta(description="motion-cueing algorithm at the start (none: no platform)")
    ] = "none"
    cueing_parameters: Annotated[
        dict[str, int | float | str | list[float]],
        msgspec.Meta(description="fields of the algorithm's parameters replaced (SI; empty: its defaults)"),
    ] = {}
    control_delay_s: Annotated[
        float, msgspec.Meta(description="added time delay of the pilot's controls, s (whole ticks)")
    ] = 0.0
    sp_damping_scale: Annotated[
        float, msgspec.Meta(description="short-period damping ratio scale flown (1: the bare aircraft)")
    ] = 1.0
    flap_deg: Annotated[float, msgspec.Meta(description="flap deflection flown, deg (0: up)")] = 0.0


class Event(Message, frozen=True):
    """Something that happened: a run started or ended, a node joined, a bad message, a crash."""

    kind: str
    text: str = ""


Vec6 = tuple[float, float, float, float, float, float]
CueingMode = Literal["running", "stopping", "fault"]


class PlatformCommand(Message, frozen=True):
    """What the sim's cueing stage sends the motion platform, after the safety stage (topic ``platform``).

    Platform frame (NED-like, fixed to the base: x forward, y right, z down), pose relative to neutral,
    ZYX Euler angles. ``leg_lengths_m`` are the six actuator lengths (joint to joint) the safety stage
    lets through, inside the stroke, speed and acceleration limits; ``position_m``/``euler_rad`` their
    pose by forward kinematics. ``requested_*`` is the washout algorithm's own command (None when it
    failed this step). ``limited``: the safety stage changed the request this step; ``mode`` "stopping"
    or "fault" means the platform is returning to neutral (``fault_reason`` says why).
    """

    algorithm: str
    platform: str
    period_ns: Annotated[int, msgspec.Meta(gt=0, description="cueing period (time between commands), ns")]
    position_m: Vec3
    euler_rad: Vec3
    leg_lengths_m: Vec6
    leg_speeds_mps: Vec6
    requested_position_m: Vec3 | None
    requested_euler_rad: Vec3 | None
    mode: CueingMode
    limited: bool
    limit_hits_total: Annotated[int, msgspec.Meta(ge=0)]
    fault_reason: str = ""


class CueingState(Message, frozen=True):
    """The motion the cueing stage works from and what the platform gives (topic ``cueing``).

    Aircraft: specific force (gravity included; (0, 0, -g) at rest) and angular rate at the pilot's
    head, body FRD. Platform: the same at its motion reference point, platform axes, from its last
    three achieved poses (backward differences: they trail the platform by one cueing period).
    """

    algorithm: str
    head_from_cg_body_m: Vec3
    specific_force_head_body_mps2: Vec3
    omega_head_body_radps: Vec3
    platform_specific_force_mps2: Vec3
    platform_omega_radps: Vec3


class PlatformAchieved(Message, frozen=True):
    """What the platform driver's actuators actually do (topic ``platform_achieved``).

    ``leg_lengths_m``/``leg_speeds_mps``: the actuators' achieved lengths and speeds (simulated servos,
    or hardware feedback); ``position_m``/``euler_rad`` their pose by forward kinematics (platform
    frame, relative to neutral). ``command_seq``: the last PlatformCommand taken (-1: none yet);
    ``mode`` "tracking", or "neutral" while returning to / holding neutral (``reason`` says why).
    """

    platform: str
    simulated: bool
    position_m: Vec3
    euler_rad: Vec3
    leg_lengths_m: Vec6
    leg_speeds_mps: Vec6
    command_seq: Annotated[int, msgspec.Meta(ge=-1)]
    mode: Literal["tracking", "neutral"]
    reason: str = ""


class AutopilotStatus(Message, frozen=True):
    """The autopilot's engaged modes and their targets, published when they change and at 2 Hz.

    Mode names and target names are those of :mod:`simulator.autopilot` (targets in SI: ``altitude_m``,
    ``vertical_speed_mps``, ``heading_rad``, ``bank_rad``, ``pitch_rad``, ``cas_mps``, ...). ``law`` says
    which control laws fly: ``"flightloop"`` (designed from the aircraft's linearisation) or the
    aircraft's own (``"f16_daveml"``). ``reason`` says why the last change happened (a command, a pilot
    override, a capture).
    """

    engaged: tuple[str, ...]
    targets: dict[str, float]
    law: str = "flightloop"
    reason: str = ""


TOPICS: Final[dict[str, type[Message]]] = {
    "state": State,
    "loop": LoopStats,
    "pilot": PilotInput,
    "events": Event,
    "run": RunInfo,
    "platform": PlatformCommand,
    "cueing": CueingState,
    "platform_achieved": PlatformAchieved,
    "autopilot": AutopilotStatus,
}
"""Topic name (last part of ``flightloop/<run>/<topic>``) -> its message class."""


class SeekRequest(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """Run control: jump to a sim time of a recording (s from its first message)."""

    t_s: Annotated[float, msgspec.Meta(ge=0.0, description="sim time to seek to, s")]


class SpeedRequest(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """Run control: run at ``speed`` times real time."""

    speed: Annotated[float, msgspec.Meta(gt=0.0, le=1e6, description="x real time")]


class CueingRequest(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """Run control: switch the motion-cueing algorithm live (classical, optimal, mpc, neutral)."""

    algorithm: Annotated[str, msgspec.Meta(max_length=32, description="washout algorithm name")]


class AutopilotRequest(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """Run control: engage or disengage autopilot modes and set their targets, all or nothing.

    ``disengage`` is applied first (``"all"`` drops every mode), then ``engage``, then ``targets``
    (SI units, names as in :class:`AutopilotStatus`). A mode engaged without a target holds the value
    the aircraft has when it engages. An unknown mode, an unknown target or one out of its allowed range
    refuses the whole request, and the reply says which and the range.
    """

    engage: tuple[Annotated[str, msgspec.Meta(max_length=32)], ...] = ()
    disengage: tuple[Annotated[str, msgspec.Meta(max_length=32)], ...] = ()
    targets: dict[Annotated[str, msgspec.Meta(max_length=32)], float] = {}


class TurbulenceRequest(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """Run control: switch the continuous turbulence (MIL-F-8785C severity) live; ``model`` None keeps
    the run's (dryden or von_karman)."""

    severity: Literal["none", "light", "moderate", "severe"]
    model: Literal["dryden", "von_karman"] | None = None


class LoadRequest(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """Run control: fly another aircraft (at its default trim) or a scenario (path or shipped name) from
    the sim's next tick on, in the same run: sim time goes on (logs never go back), the run's rate, mode,
    duration and motion platform stay; a new RunInfo says what flies. Give exactly one of the two."""

    aircraft: Annotated[str, msgspec.Meta(max_length=64, description="aircraft key, e.g. f16")] = ""
    scenario: Annotated[str, msgspec.Meta(max_length=256, description="scenario path or shipped name")] = ""


class CommandReply(msgspec.Struct, frozen=True, omit_defaults=True):
    """The answer to every run-control command: success and the node's state after it, or the error.

    ``t_s`` is the node's sim time (the sim) or the time of the next message (a replay), s.
    """

    ok: bool
    error: str | None = None
    t_s: float | None = None
    speed: float | None = None
    paused: bool | None = None
    finished: bool | None = None
    end_s: float | None = None
    """A replay: the time of the recording's last message, s from its first (the timeline's end)."""
    algorithm: str | None = None
    """The cueing algorithm in use after the command (the sim with a motion platform)."""
    autopilot: AutopilotStatus | None = None
    """The autopilot's modes and targets after an ``autopilot`` command."""
    loaded: str | None = None
    """What a ``load`` command has the sim fly from its next tick (e.g. ``aircraft f16``)."""
    turbulence: str | None = None
    """The turbulence severity the sim switches to after a ``turbulence`` command."""


COMMANDS: Final[dict[str, type[msgspec.Struct] | None]] = {
    "pause": None,
    "resume": None,
    "status": None,
    "reset": None,
    "seek": SeekRequest,
    "speed": SpeedRequest,
    "cueing": CueingRequest,
    "autopilot": AutopilotRequest,
    "turbulence": TurbulenceRequest,
    "load": LoadRequest,
}
"""Run-control commands, answered as Zenoh queryables ``flightloop/<run>/cmd/<name>``: name -> the
request type (None: no payload). A node answers the commands that make sense for it: the sim pause,
resume, status, reset and turbulence (and cueing, with a motion platform); a replay pause, resume,
status, seek and speed."""

RUN_STARTED: Final = "run_started"
"""``Event.kind`` published right after RunInfo."""
RUN_ENDED: Final = "run_ended"
"""``Event.kind`` of the last message a sim publishes for a run."""

M = TypeVar("M")

_encoder = msgspec.json.Encoder()
_decoders: dict[type, msgspec.json.Decoder] = {}


class Stamp(msgspec.Struct):
    """Just the time and sequence fields of any message (cheap partial decode)."""

    t_ns: int
    seq: int


def encode(message: msgspec.Struct) -> bytes:
    """Encode a message to its JSON bytes (the bytes used on the bus and in the log)."""
    return _encoder.encode(message)


def decode(data: bytes | bytearray | memoryview, message_type: type[M]) -> M:
    """Decode and validate JSON bytes as ``message_type``; raises msgspec errors naming the field."""
    decoder = _decoders.get(message_type)
    if decoder is None:
        decoder = _decoders[message_type] = msgspec.json.Decoder(message_type)
    return decoder.decode(data)


def stamp_of(data: bytes | bytearray | memoryview) -> Stamp:
    """Read ``t_ns`` and ``seq`` of any encoded message without decoding the rest."""
    return decode(data, Stamp)


SCHEMA_VERSION_KEY: Final = "x-flightloop-schema-version"
"""Keyword of a message's JSON Schema that holds its ``schema_version`` (an annotation: validators
ignore it). A logged schema without it was written before versions were (its version is inferred from
its fields: :mod:`recordings.upgrade`)."""


def json_schema(message_type: type[msgspec.Struct]) -> dict[str, Any]:
    """JSON Schema (draft 2020-12) of a message, self-contained, with the message itself at the top."""
    schema = msgspec.json.schema(message_type)
    definitions = schema.pop("$defs", {})
    top = dict(definitions.pop(message_type.__name__))
    if definitions:
        top["$defs"] = definitions
    top["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    version = getattr(message_type, "schema_version", None)
    if version is not None:
        top[SCHEMA_VERSION_KEY] = version
    return top
