"""Messages recorded with earlier schema versions, read as the current messages.

Every bus message type has a schema version (``schema_version`` in :mod:`simulator.messages`), which
the recorder writes into the channel's JSON Schema (keyword ``SCHEMA_VERSION_KEY``). On read (replay,
:func:`recordings.load`, ``log info``/``log export``, re-simulation) an :class:`Upgrader` looks at each
channel's schema: a channel of the current version is passed through byte for byte; one of an earlier
version has each message upgraded one version at a time by :data:`UPGRADES`, validated as the current
message and re-encoded, so every consumer gets current messages. Logs written before versions were
written carry no version: it is inferred from the fields their schema lists (the current version's
required fields, else :data:`REQUIRED_FIELDS` of each earlier version). A version newer than this
flightloop's, or one it cannot tell, raises :class:`RecordingError` naming the channel, the message type
and the version. Nothing is dropped: a message that does not upgrade (a malformed recording) is passed
on as recorded, for the consumer to count as bad, and the :class:`Upgrader` counts both.

State 1 -> 2 (commit 6fdd4ce added geodetic position, EAS, CAS and the forces and moments):

* ``lat_deg``/``lon_deg`` from the recorded NED position over the run's flat-Earth origin
  (:func:`simulator.earth.flat_earth_geodetic_deg`, as the sim computes them): RunInfo carries no
  origin, so it is the ``[origin]`` of the scenario the run flew (the ``run_info`` metadata names it,
  its copy is attached to the log: both are in every part of a split log), or (0, 0) for a ``fly`` run
  (the origin ``fly`` flies) or a scenario that cannot be read any more (the upgrade notes say which);
* ``eas_mps`` = sqrt(2 q̄ / ρ0) from the recorded q̄, ``cas_mps`` from TAS in the standard atmosphere at
  ``h_msl_m``: the sim's own formulas (:func:`simulator.airframe.outputs`), so they are the values the
  current sim publishes for the recorded state, bit for bit;
* the aerodynamic and propulsive forces and moments were not recorded and cannot be told apart from the
  specific force: None (JSON null), which State accepts and every consumer shows as unavailable.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any, Final

import msgspec

from recordings.reader import RecordingError, read_messages, read_summary
from simulator import atmosphere, bus
from simulator.earth import flat_earth_geodetic_deg
from simulator.messages import SCHEMA_VERSION_KEY, TOPICS, Message, decode, encode, json_schema

DEFAULT_ORIGIN_LAT_LON_DEG: Final = (0.0, 0.0)
"""The flat-Earth origin of a run that names none (every ``fly`` run), deg."""


@dataclass(frozen=True)
class UpgradeContext:
    """What an upgrade may need beyond the message: the run's flat-Earth origin (deg) and whence."""

    origin_lat_lon_deg: tuple[float, float] = DEFAULT_ORIGIN_LAT_LON_DEG
    origin_source: str = "the default origin"


Upgrade = Callable[[dict[str, Any], UpgradeContext], dict[str, Any]]
"""Takes a message of version v (a decoded JSON object) to version v + 1."""


def _state_1_to_2(message: dict[str, Any], context: UpgradeContext) -> dict[str, Any]:
    """State 1 -> 2: lat/lon (deg) over the origin, EAS and CAS (m/s), forces and moments null."""
    north, east, _down = message["position_ned_m"]
    lat_deg, lon_deg = flat_earth_geodetic_deg(north, east, context.origin_lat_lon_deg)
    qbar_pa, tas_mps = message["qbar_pa"], message["tas_mps"]
    return {
        **message,
        "lat_deg": lat_deg,
        "lon_deg": lon_deg,
        "eas_mps": math.sqrt(2.0 * qbar_pa / atmosphere.RHO0_KGPM3),
        "cas_mps": atmosphere.calibrated_airspeed_mps(tas_mps, atmosphere.isa(message["h_msl_m"])),
        "force_aero_body_n": None,
        "moment_aero_body_nm": None,
        "force_propulsion_body_n": None,
        "moment_propulsion_body_nm": None,
    }


UPGRADES: Final[dict[tuple[str, int], Upgrade]] = {("State", 1): _state_1_to_2}
"""(message type, version v) -> the upgrade of its messages from v to v + 1."""

UPGRADE_NOTES: Final[dict[tuple[str, int], str]] = {
    ("State", 1): "lat/lon over {origin}; EAS and CAS from q̄, TAS and altitude; forces and moments "
    "not recorded (null)",
}
"""(message type, version v) -> what the upgrade from v derives and what it marks unavailable."""

_STATE_1_FIELDS: Final = (
    "t_ns seq aircraft position_ned_m h_msl_m v_ned_mps v_body_mps q_body_to_ned euler_rad omega_body_radps "
    "specific_force_body_mps2 alpha_rad beta_rad tas_mps mach qbar_pa controls"
)
REQUIRED_FIELDS: Final[dict[tuple[str, int], frozenset[str]]] = {
    ("State", 1): frozenset(_STATE_1_FIELDS.split()),
}
"""(message type, earlier version) -> the fields that version required: how the version of a schema
written before versions were (no ``SCHEMA_VERSION_KEY``) is told."""


def _current_required(message_type: type[Message]) -> frozenset[str]:
    return frozenset(json_schema(message_type).get("required", ()))


def recorded_version(message_type: type[Message], schema: dict[str, Any]) -> object:
    """The schema version of a logged JSON Schema of ``message_type``: its ``SCHEMA_VERSION_KEY`` as
    written (an int, unless the log is bad), or for an unmarked schema the newest version whose
    required fields it all lists; None if it matches none."""
    if SCHEMA_VERSION_KEY in schema:
        return schema[SCHEMA_VERSION_KEY]
    fields = set(schema.get("properties", {}))
    name = message_type.__name__
    for version in range(message_type.schema_version, 0, -1):
        if version == message_type.schema_version:
            required: frozenset[str] | None = _current_required(message_type)
        else:
            required = REQUIRED_FIELDS.get((name, version))
        if required is not None and required <= fields:
            return version
    return None


_TYPES: Final = {message_type.__name__: message_type for message_type in TOPICS.values()}


def version_label(schema_name: str | None, schema_data: bytes) -> str:
    """`` v<N>`` for a logged schema of a flightloop message type (`` v?`` if it cannot be told), ``""``
    for any other schema (Foxglove's, none)."""
    message_type = _TYPES.get(schema_name or "")
    if message_type is None or not schema_data:
        return ""
    try:
        schema = msgspec.json.decode(schema_data)
    except msgspec.DecodeError:
        return " v?"
    version = recorded_version(message_type, schema) if isinstance(schema, dict) else None
    return f" v{version}" if isinstance(version, int) else " v?"


@dataclass
class ChannelUpgrade:
    """One channel of a log whose messages are upgraded on read, and how that went (counts)."""

    topic: str
    """The recorded topic key, e.g. ``flightloop/live/state``."""
    message_type: type[Message]
    version: int
    """The recorded schema version (below the current one)."""
    upgraded: int = 0
    failed: int = 0
    """Messages that did not upgrade (not a valid message of the recorded version): passed as recorded."""
    first_error: str = ""

    def describe(self, context: UpgradeContext) -> str:
        """One line: the channel, the counts, the versions and what the upgrades derive."""
        name, current = self.message_type.__name__, self.message_type.schema_version
        notes = "; ".join(
            UPGRADE_NOTES[(name, v)].format(origin=context.origin_source)
            for v in range(self.version, current)
        )
        failed = (
            f", {self.failed} not upgradable (passed as recorded: {self.first_error})" if self.failed else ""
        )
        return (
            f"{self.topic}: {self.upgraded} {name} message(s) from schema version {self.version} to "
            f"{current}{failed} ({notes})"
        )


def _schema_problem(path: str, topic_key: str, message_type: type[Message], version: object) -> str | None:
    """Why this flightloop cannot read a channel of ``message_type`` at ``version``, or None."""
    name, current = message_type.__name__, message_type.schema_version
    where = f"{path}: channel {topic_key}"
    readable = f"this flightloop reads {name} versions 1 to {current}"
    if version is None:
        return f"{where}: {name} schema of an unknown version ({readable})"
    if not isinstance(version, int) or isinstance(version, bool) or version < 1:
        return f"{where}: {name} schema version {version!r} is unknown ({readable})"
    if version > current:
        return (
            f"{where}: {name} schema version {version} is newer than this flightloop reads ({name} up to "
            f"version {current}); read the log with the flightloop that wrote it or a newer one"
        )
    if any((name, v) not in UPGRADES for v in range(version, current)):
        return f"{where}: {name} schema version {version} has no upgrade to {current} ({readable})"
    return None


class Upgrader:
    """Reads a log's channels' schema versions and upgrades the messages of the earlier ones.

    Call it with ``(topic_key, payload)`` for every message read: it returns the payload itself for a
    channel of the current version (or not a flightloop message), the upgraded message's bytes
    otherwise. Raises :class:`RecordingError` at construction for a version it cannot read.
    """

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = os.fspath(path)
        summary = read_summary(path)
        run = summary.metadata.get("flightloop", {}).get("run")
        prefix = bus.key(run, "") if run else None
        self.channels: dict[str, ChannelUpgrade] = {}
        """Topic key -> its upgrade, for the channels of an earlier version only."""
        problems = []
        for topic_key, channel in summary.channels.items():
            if prefix is None or not topic_key.startswith(prefix) or channel.schema_encoding != "jsonschema":
                continue
            message_type = TOPICS.get(topic_key[len(prefix) :])
            if message_type is None:
                continue
            if channel.schema_name != message_type.__name__:
                problems.append(
                    f"{self.path}: channel {topic_key}: schema {channel.schema_name!r} is not the "
                    f"{message_type.__name__} this flightloop reads on that topic"
                )
                continue
            try:
                schema = msgspec.json.decode(channel.schema_data)
            except msgspec.DecodeError as error:
                raise RecordingError(
                    f"{self.path}: channel {topic_key}: its schema is not JSON: {error}"
                ) from None
            version = recorded_version(message_type, schema if isinstance(schema, dict) else {})
            problem = _schema_problem(self.path, topic_key, message_type, version)
            if problem is not None:
                problems.append(problem)
            elif isinstance(version, int) and version < message_type.schema_version:
                self.channels[topic_key] = ChannelUpgrade(topic_key, message_type, version)
        if problems:
            raise RecordingError("; ".join(problems))
        self.context = self._context(summary.metadata.get("run_info")) if self.channels else UpgradeContext()

    def _context(self, run_info: dict[str, str] | None) -> UpgradeContext:
        """The run's flat-Earth origin: its scenario's, else the default (see the module doc)."""
        if run_info is None:
            return UpgradeContext(origin_source="the default origin (0, 0) (the log has no RunInfo)")
        scenario = run_info.get("scenario", "")
        if not scenario:
            return UpgradeContext(origin_source="the origin (0, 0) of a fly run")
        from recordings.resim import attached_scenario

        try:
            origin = attached_scenario(scenario, self.path).origin_lat_lon_deg
        except (RecordingError, ValueError) as error:
            return UpgradeContext(origin_source=f"the default origin (0, 0) (its scenario: {error})")
        name = os.path.basename(scenario)
        return UpgradeContext(origin, f"scenario {name}'s origin ({origin[0]:g}, {origin[1]:g})")

    def __call__(self, topic_key: str, payload: bytes) -> bytes:
        channel = self.channels.get(topic_key)
        if channel is None:
            return payload
        message_type = channel.message_type
        try:
            value = msgspec.json.decode(payload)
            for version in range(channel.version, message_type.schema_version):
                value = UPGRADES[(message_type.__name__, version)](value, self.context)
            upgraded = encode(decode(msgspec.json.encode(value), message_type))
        except (msgspec.DecodeError, msgspec.ValidationError, ValueError, KeyError, TypeError) as error:
            channel.failed += 1
            channel.first_error = channel.first_error or f"{type(error).__name__}: {error}"
            return payload
        channel.upgraded += 1
        return upgraded

    def read(self, log_time_order: bool = True) -> Iterator[tuple[str, int, int, bytes]]:
        """Every message of the log as :func:`recordings.reader.read_messages` yields it, upgraded."""
        for topic_key, log_time, publish_time, payload in read_messages(self.path, log_time_order):
            yield topic_key, log_time, publish_time, self(topic_key, payload)

    @property
    def upgraded(self) -> int:
        """Messages upgraded so far, all channels."""
        return sum(channel.upgraded for channel in self.channels.values())

    def report_lines(self) -> list[str]:
        """One line per upgraded channel (none for a log of current versions)."""
        return [channel.describe(self.context) for channel in self.channels.values()]
