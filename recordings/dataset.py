"""A recording as numpy arrays: :func:`load` gives one :class:`Topic` per topic, columns per field.

Time base: every topic's ``t_s`` is the messages' sim time in seconds (MCAP ``log_time`` / 1e9), the
one clock all topics share, so arrays of different topics line up by ``t_s`` (use
:meth:`Recording.interpolate` to put a field on another topic's times). ``wall_s`` is the wall time
at reception (Unix s).

Columns: nested fields are flattened with dots (``controls.elevator_rad``); fixed-length vectors get
component names from their frame: ``*_ned_*`` -> ``.n .e .d``, ``*_body_*`` -> ``.x .y .z``,
quaternions ``q_*`` -> ``.w .x .y .z``, ``euler_rad`` -> ``.phi .theta .psi``; any other list
``.0 .1 ...``. Numbers become float64 (a missing or null value is NaN), integers int64 where a
column has only integers, text is a numpy string array. Units come from the field names (the
project's convention, :data:`UNIT_SUFFIXES`): ``position_ned_m.n`` is in m, ``omega_body_radps.x``
in rad/s; a column without a unit suffix gets ``""``.

Only messages that decode as JSON objects are loaded; the recorder's malformed-message records are
counted in ``Recording.skipped``. Messages recorded with an earlier schema version are upgraded to the
current ones first (:mod:`recordings.upgrade`; ``Recording.upgrades`` says what); a vector the message
marks unavailable (null, e.g. the forces of an upgraded State) gets NaN component columns.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any, Final

import msgspec
import numpy as np

from recordings.reader import RecordingError, read_summary
from recordings.upgrade import Upgrader
from simulator.messages import TOPICS

UNIT_SUFFIXES: Final = (
    ("_mps2", "m/s^2"),
    ("_radps", "rad/s"),
    ("_mps", "m/s"),
    ("_m2", "m^2"),
    ("_rad", "rad"),
    ("_deg", "deg"),
    ("_pa", "Pa"),
    ("_ns", "ns"),
    ("_us", "us"),
    ("_hz", "Hz"),
    ("_kg", "kg"),
    ("_k", "K"),
    ("_nm", "N m"),
    ("_n", "N"),
    ("_s", "s"),
    ("_m", "m"),
)
"""Field-name suffix -> unit, longest first (DESIGN.md: a field name says its unit)."""

DIMENSIONLESS: Final = frozenset(
    {"mach", "throttle", "stick_pitch", "stick_roll", "pedal", "realtime_factor", "seq", "tick", "ticks"}
)


NAMED_UNITS: Final = {
    "sec": "s",
    "nsec": "ns",
    "translation": "m",
    "position": "m",
    "rotation": "1",
    "orientation": "1",
}
"""Units of the Foxglove schemas' field names (which carry no unit suffix)."""


def unit_of(column: str) -> str:
    """The unit of a column from its field name (``"1"`` for a known pure number, ``""`` if unknown)."""
    parts = column.split(".")
    name = parts[-1]
    known = name in DIMENSIONLESS or name in NAMED_UNITS or any(name.endswith(s) for s, _ in UNIT_SUFFIXES)
    if len(parts) > 1 and not known:
        name = parts[-2]  # a vector component: the unit is the vector's
    if name in DIMENSIONLESS or name.startswith("q_"):
        return "1"
    if name in NAMED_UNITS:
        return NAMED_UNITS[name]
    for suffix, unit in UNIT_SUFFIXES:
        if name.endswith(suffix):
            return unit
    return ""


def _component_names(name: str, length: int) -> list[str]:
    if name.startswith("q_") and length == 4:
        return ["w", "x", "y", "z"]
    if name == "euler_rad" and length == 3:
        return ["phi", "theta", "psi"]
    if "_ned_" in name and length == 3:
        return ["n", "e", "d"]
    if "_body_" in name and length == 3:
        return ["x", "y", "z"]
    return [str(i) for i in range(length)]


def flatten(value: Any, prefix: str = "") -> Iterator[tuple[str, Any]]:
    """``(column, scalar)`` pairs of a decoded JSON value, named as the module doc says."""
    if isinstance(value, dict):
        for key, item in value.items():
            yield from flatten(item, f"{prefix}.{key}" if prefix else key)
    elif isinstance(value, list):
        names = _component_names(prefix.rsplit(".", 1)[-1], len(value))
        for name, item in zip(names, value, strict=True):
            yield from flatten(item, f"{prefix}.{name}")
    else:
        yield prefix, value


class MissingDataError(RecordingError, KeyError):
    """A topic or column the recording does not hold: a KeyError for lookups, a RecordingError (one line
    on the command line) for the commands that need it."""

    def __str__(self) -> str:
        return str(self.args[0])


@dataclass(frozen=True)
class Topic:
    """One topic of a recording: times and one array per column (all of the same length)."""

    key: str
    """The recorded topic key, e.g. ``flightloop/live/state``."""
    t_s: np.ndarray
    """Sim time of each message, s."""
    wall_s: np.ndarray
    """Wall time at reception, Unix s."""
    columns: dict[str, np.ndarray]
    units: dict[str, str]

    def __len__(self) -> int:
        return len(self.t_s)

    def __getitem__(self, column: str) -> np.ndarray:
        try:
            return self.columns[column]
        except KeyError:
            raise MissingDataError(
                f"topic {self.key} has no column {column!r}; it has {', '.join(self.columns)}"
            ) from None


@dataclass(frozen=True)
class Recording:
    """A whole recording: topics by short name (``state``, ``loop``, ``foxglove/tf``...), metadata."""

    path: str
    topics: dict[str, Topic]
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    skipped: int = 0
    """Messages that were not JSON objects (recorded malformed payloads)."""
    upgrades: tuple[str, ...] = ()
    """Channels upgraded from an earlier schema version on load, one line each (none: nothing)."""

    def __getitem__(self, topic: str) -> Topic:
        try:
            return self.topics[topic]
        except KeyError:
            raise MissingDataError(
                f"{self.path} has no topic {topic!r}; it has {', '.join(self.topics)}"
            ) from None

    def run_at(self, start_s: float, end_s: float) -> dict[str, Any]:
        """The RunInfo in effect from ``start_s`` to ``end_s`` (sim time, s): the last one published at or
        before ``start_s``, as column → value. ValueError when there is none, or when another starts
        inside the window (a ``load`` changed the aircraft or scenario there)."""
        run = self.topics.get("run")
        before = [] if run is None else np.flatnonzero(run.t_s <= start_s + 1e-9)
        if not len(before):
            raise ValueError(f"{self.path}: no RunInfo at or before {start_s:g} s: cannot tell the aircraft")
        assert run is not None
        later = run.t_s[(run.t_s > start_s + 1e-9) & (run.t_s < end_s - 1e-9)]
        if len(later):
            raise ValueError(
                f"{self.path}: the run changed at {later[0]:g} s (a load), inside the window {start_s:g}-"
                f"{end_s:g} s: take a window before or after it"
            )
        i = int(before[-1])
        return {column: values[i] for column, values in run.columns.items()}

    def interpolate(self, topic: str, column: str, t_s: np.ndarray) -> np.ndarray:
        """A numeric column of ``topic`` linearly interpolated at sim times ``t_s`` (s)."""
        source = self[topic]
        return np.interp(t_s, source.t_s, source[column].astype(float))


def _column_array(values: list[Any]) -> np.ndarray:
    if all(isinstance(v, bool) for v in values):
        return np.array(values, dtype=bool)
    if all(isinstance(v, int) and not isinstance(v, bool) for v in values):
        return np.array(values, dtype=np.int64)
    if all(v is None or (isinstance(v, int | float) and not isinstance(v, bool)) for v in values):
        return np.array([np.nan if v is None else v for v in values], dtype=np.float64)
    return np.array(["" if v is None else str(v) for v in values], dtype=str)


def _vector_lengths(message_type: type) -> dict[str, int]:
    """Field -> length of the fixed-length vectors a message type may leave null (unavailable)."""
    lengths = {}
    for item in msgspec.inspect.type_info(message_type).fields:  # type: ignore[attr-defined]
        if isinstance(item.type, msgspec.inspect.UnionType):
            for member in item.type.types:
                if isinstance(member, msgspec.inspect.TupleType):
                    lengths[item.name] = len(member.item_types)
    return lengths


def _short_name(topic_key: str, run: str | None) -> str:
    prefix = f"flightloop/{run}/" if run else None
    if prefix and topic_key.startswith(prefix):
        return topic_key[len(prefix) :]
    return topic_key


def load(path: str | os.PathLike[str]) -> Recording:
    """Load a flightloop recording into numpy arrays; RecordingError names a bad or foreign file.

    A truncated file (killed recorder) must be recovered first: ``flightloop log recover``.
    """
    name = os.fspath(path)
    summary = read_summary(path)
    if "flightloop" not in summary.metadata:
        raise RecordingError(
            f"{name}: not a flightloop recording (valid MCAP, but no 'flightloop' metadata record; "
            f"topics: {', '.join(sorted(summary.channels)) or 'none'})"
        )
    run = summary.metadata["flightloop"].get("run")
    rows: dict[str, list[tuple[int, int, dict[str, Any]]]] = {}
    skipped = 0
    decoder = msgspec.json.Decoder()
    upgrader = Upgrader(path)
    prefix = f"flightloop/{run}/" if run else ""
    vectors = {prefix + topic: _vector_lengths(message_type) for topic, message_type in TOPICS.items()}
    for topic_key, log_time, publish_time, payload in upgrader.read():
        try:
            value = decoder.decode(payload)
        except msgspec.DecodeError:
            skipped += 1
            continue
        if not isinstance(value, dict):
            skipped += 1
            continue
        for name, length in vectors.get(topic_key, {}).items():
            if name in value and value[name] is None:
                value[name] = [None] * length
        rows.setdefault(topic_key, []).append((log_time, publish_time, dict(flatten(value))))
    topics: dict[str, Topic] = {}
    for topic_key, items in rows.items():
        names: dict[str, None] = {}
        for _l, _p, flat in items:
            names.update(dict.fromkeys(flat))
        columns = {column: _column_array([flat.get(column) for _l, _p, flat in items]) for column in names}
        topics[_short_name(topic_key, run)] = Topic(
            key=topic_key,
            t_s=np.array([log for log, _p, _f in items], dtype=np.int64) * 1e-9,
            wall_s=np.array([pub for _l, pub, _f in items], dtype=np.int64) * 1e-9,
            columns=columns,
            units={column: unit_of(column) for column in columns},
        )
    return Recording(
        path=name, topics=topics, metadata=summary.metadata, skipped=skipped,
        upgrades=tuple(upgrader.report_lines()),
    )  # fmt: skip
