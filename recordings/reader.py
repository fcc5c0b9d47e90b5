"""Minimal reader of flightloop MCAP recordings.

:func:`read_messages` yields every message as ``(topic, log_time_ns, publish_time_ns, payload)``;
:func:`read_summary` returns message counts per channel and the metadata records;
:func:`read_attachments` the attached files. Any file that is
missing, truncated, corrupt or not MCAP raises :class:`RecordingError` naming the file.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Final

from mcap.reader import make_reader

MCAP_MAGIC: Final = b"\x89MCAP0\r\n"


class RecordingError(ValueError):
    """A recording could not be read: missing, truncated, corrupt, or not an MCAP file."""


@dataclass(frozen=True)
class ChannelSummary:
    """One channel of a recording."""

    topic: str
    message_encoding: str
    schema_name: str | None
    """Name of the channel's schema (the message class), ``None`` for a schema-less channel."""
    schema_encoding: str | None
    message_count: int
    schema_data: bytes = field(default=b"", repr=False)
    """The schema's bytes (a JSON Schema for flightloop's channels), ``b""`` for a schema-less channel."""


@dataclass(frozen=True)
class RecordingSummary:
    """What a recording holds (times in ns)."""

    path: str
    channels: dict[str, ChannelSummary]
    """Topic -> channel; a topic recorded on several channels adds up into one entry."""
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    """Metadata record name -> its key/value pairs (a repeated name keeps the last record)."""
    message_count: int = 0
    start_log_time_ns: int = 0
    end_log_time_ns: int = 0

    def counts(self) -> dict[str, int]:
        """Topic -> number of messages."""
        return {topic: channel.message_count for topic, channel in self.channels.items()}


def _check_file(path: str | os.PathLike[str]) -> str:
    name = os.fspath(path)
    try:
        size = os.path.getsize(name)
        with open(name, "rb") as stream:
            head = stream.read(len(MCAP_MAGIC))
            stream.seek(max(0, size - len(MCAP_MAGIC)))
            tail = stream.read(len(MCAP_MAGIC))
    except FileNotFoundError:
        raise RecordingError(f"{name}: no such recording") from None
    except OSError as error:
        raise RecordingError(f"{name}: cannot read: {error.strerror or error}") from None
    if head != MCAP_MAGIC:
        raise RecordingError(f"{name}: not an MCAP file (bad magic)")
    if size < 2 * len(MCAP_MAGIC) or tail != MCAP_MAGIC:
        raise RecordingError(
            f"{name}: truncated MCAP file (no closing magic; recorder killed? see flightloop log recover)"
        )
    return name


def read_messages(
    path: str | os.PathLike[str], log_time_order: bool = True
) -> Iterator[tuple[str, int, int, bytes]]:
    """Yield ``(topic, log_time_ns, publish_time_ns, payload_bytes)`` for every message.

    ``log_time_order`` sorts by log time (sim time; ties keep file order); ``False`` gives file order.
    Raises RecordingError naming the file if it cannot be read completely.
    """
    name = _check_file(path)
    try:
        with open(name, "rb") as stream:
            reader = make_reader(stream, validate_crcs=True)
            for _schema, channel, message in reader.iter_messages(log_time_order=log_time_order):
                yield channel.topic, message.log_time, message.publish_time, bytes(message.data)
    except RecordingError:
        raise
    except Exception as error:  # the mcap library raises many kinds on corrupt data
        raise RecordingError(f"{name}: corrupt MCAP file: {type(error).__name__}: {error}") from error


def read_attachments(path: str | os.PathLike[str]) -> list[tuple[str, str, bytes]]:
    """``(name, media_type, data)`` of every attachment of a recording; RecordingError names a bad file."""
    name = _check_file(path)
    try:
        with open(name, "rb") as stream:
            reader = make_reader(stream, validate_crcs=True)
            return [(a.name, a.media_type, bytes(a.data)) for a in reader.iter_attachments()]
    except Exception as error:
        raise RecordingError(f"{name}: corrupt MCAP file: {type(error).__name__}: {error}") from error


def read_summary(path: str | os.PathLike[str]) -> RecordingSummary:
    """Message counts per channel and metadata of a recording; RecordingError names a bad file."""
    name = _check_file(path)
    try:
        with open(name, "rb") as stream:
            reader = make_reader(stream, validate_crcs=True)
            summary = reader.get_summary()
            if summary is None or summary.statistics is None:
                raise RecordingError(f"{name}: MCAP file has no summary statistics")
            channels: dict[str, ChannelSummary] = {}
            for channel_id, channel in summary.channels.items():
                schema = summary.schemas.get(channel.schema_id)
                count = summary.statistics.channel_message_counts.get(channel_id, 0)
                previous = channels.get(channel.topic)
                channels[channel.topic] = ChannelSummary(
                    topic=channel.topic,
                    message_encoding=channel.message_encoding,
                    schema_name=schema.name if schema else None,
                    schema_encoding=schema.encoding if schema else None,
                    message_count=count + (previous.message_count if previous else 0),
                    schema_data=bytes(schema.data) if schema else b"",
                )
            metadata = {record.name: dict(record.metadata) for record in reader.iter_metadata()}
            stats = summary.statistics
            return RecordingSummary(
                path=name,
                channels=channels,
                metadata=metadata,
                message_count=stats.message_count,
                start_log_time_ns=stats.message_start_time,
                end_log_time_ns=stats.message_end_time,
            )
    except RecordingError:
        raise
    except Exception as error:
        raise RecordingError(f"{name}: corrupt MCAP file: {type(error).__name__}: {error}") from error
