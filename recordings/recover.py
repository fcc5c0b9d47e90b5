"""Recovery of a damaged recording: every complete, intact chunk of it, into a new valid MCAP file.

A recorder killed with SIGKILL (or a full disk, or a power cut) leaves a file without its summary
and footer, usually ending inside a chunk. :func:`recover` reads the damaged file record by record
from the start, keeps every schema, channel, metadata record and attachment, and every chunk that is
complete and whose CRC checks; it stops at the first record that is cut off or unreadable. The
messages it kept are written, in their file order and byte for byte, into a new MCAP file (zstd
chunks, with summary and indexes), with a ``recovery`` metadata record saying what was kept and lost.
Since the recorder closes a chunk at least every 0.5 s of wall time, a killed recorder loses at most
its last open chunk (about 0.5 s) plus what was still queued in its writer.

``flightloop log recover DAMAGED.mcap OUT.mcap`` runs it from the command line.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

from mcap.records import Attachment, Channel, Chunk, DataEnd, Footer, Header, Message, Metadata, Schema
from mcap.stream_reader import StreamReader, breakup_chunk
from mcap.writer import CompressionType, Writer

from recordings.reader import MCAP_MAGIC, RecordingError


@dataclass(frozen=True)
class RecoveryReport:
    """What :func:`recover` kept and dropped (counts of records, messages, bytes)."""

    source: str
    out: str
    messages: int
    chunks_kept: int
    chunks_corrupt: int
    attachments: int
    metadata: int
    complete: bool
    """The damaged file was in fact whole (it had its footer)."""
    bytes_read: int
    bytes_unreadable: int
    """Bytes after the last record that could be read (the cut-off chunk, typically)."""
    end_log_time_ns: int
    stopped_at: str
    """Why reading stopped: ``"footer"`` or the error at the first unreadable record."""


def recover(damaged: str | os.PathLike[str], out: str | os.PathLike[str]) -> RecoveryReport:
    """Copy everything readable of ``damaged`` into a new, valid MCAP file ``out``.

    Raises RecordingError when ``damaged`` is missing or not an MCAP file at all, when not one message
    of it can be read (a garbled header: ``out`` is then not written), when ``out`` is the same file, or
    when ``out`` cannot be written.
    """
    source, target = os.fspath(damaged), os.fspath(out)
    try:
        size = os.path.getsize(source)
        with open(source, "rb") as stream:
            head = stream.read(len(MCAP_MAGIC))
    except FileNotFoundError:
        raise RecordingError(f"{source}: no such recording") from None
    except OSError as error:
        raise RecordingError(f"{source}: cannot read: {error.strerror or error}") from None
    if head != MCAP_MAGIC:
        raise RecordingError(f"{source}: not an MCAP file (bad magic): nothing to recover")
    if os.path.exists(target) and os.path.samefile(source, target):
        raise RecordingError(f"{target}: the output must not be the damaged file itself")

    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    messages: list[Message] = []
    extras: list[Metadata | Attachment] = []
    chunks_kept = chunks_corrupt = 0
    stopped_at = "end of file"
    complete = False
    header_profile, bytes_read = "", len(MCAP_MAGIC)
    with open(source, "rb") as stream:
        reader = StreamReader(stream, skip_magic=False, emit_chunks=True, validate_crcs=False)
        records = reader.records
        while True:
            try:
                record = next(records)
            except StopIteration:
                break
            except Exception as error:  # cut off or garbled: everything before it is kept
                stopped_at = f"{type(error).__name__}: {error}" if str(error) else type(error).__name__
                break
            bytes_read = stream.tell()
            if isinstance(record, Header):
                header_profile = record.profile
            elif isinstance(record, Chunk):
                try:
                    inner = breakup_chunk(record, validate_crc=True)
                except Exception:
                    chunks_corrupt += 1
                    continue
                chunks_kept += 1
                for item in inner:
                    _keep(item, schemas, channels, messages)
            elif isinstance(record, Schema | Channel | Message):
                _keep(record, schemas, channels, messages)
            elif isinstance(record, Metadata | Attachment):
                extras.append(record)
            elif isinstance(record, Footer):
                complete, stopped_at = True, "footer"
                break
            elif isinstance(record, DataEnd):
                continue
    bytes_read = min(bytes_read, size)
    if not messages:
        raise RecordingError(f"{source}: not one message could be read ({stopped_at}): nothing to recover")
    end_log_time = max((m.log_time for m in messages), default=0)
    report = RecoveryReport(
        source=source,
        out=target,
        messages=len(messages),
        chunks_kept=chunks_kept,
        chunks_corrupt=chunks_corrupt,
        attachments=sum(isinstance(e, Attachment) for e in extras),
        metadata=sum(isinstance(e, Metadata) for e in extras),
        complete=complete,
        bytes_read=bytes_read,
        bytes_unreadable=size - bytes_read if not complete else 0,
        end_log_time_ns=end_log_time,
        stopped_at=stopped_at,
    )
    try:
        with open(target, "wb") as output:
            _write(output, header_profile, schemas, channels, messages, extras, report)
    except OSError as error:
        raise RecordingError(f"{target}: cannot write: {error.strerror or error}") from None
    return report


def _keep(
    record: object, schemas: dict[int, Schema], channels: dict[int, Channel], messages: list[Message]
) -> None:
    if isinstance(record, Schema):
        schemas[record.id] = record
    elif isinstance(record, Channel):
        channels[record.id] = record
    elif isinstance(record, Message) and record.channel_id in channels:
        messages.append(record)


def _write(
    output,
    profile: str,
    schemas: dict[int, Schema],
    channels: dict[int, Channel],
    messages: list[Message],
    extras: list[Metadata | Attachment],
    report: RecoveryReport,
) -> None:
    writer = Writer(output, compression=CompressionType.ZSTD)
    writer.start(profile=profile, library="flightloop-recover")
    schema_ids = {
        old: writer.register_schema(name=s.name, encoding=s.encoding, data=s.data)
        for old, s in schemas.items()
    }
    channel_ids = {
        old: writer.register_channel(
            topic=c.topic,
            message_encoding=c.message_encoding,
            schema_id=schema_ids.get(c.schema_id, 0),
            metadata=dict(c.metadata),
        )
        for old, c in channels.items()
    }
    for message in messages:
        writer.add_message(
            channel_ids[message.channel_id],
            message.log_time,
            message.data,
            message.publish_time,
            message.sequence,
        )
    for extra in extras:
        if isinstance(extra, Metadata):
            writer.add_metadata(extra.name, dict(extra.metadata))
        else:
            writer.add_attachment(extra.create_time, extra.log_time, extra.name, extra.media_type, extra.data)
    writer.add_metadata(
        "recovery",
        {
            "source": report.source,
            "messages": str(report.messages),
            "chunks_kept": str(report.chunks_kept),
            "chunks_corrupt": str(report.chunks_corrupt),
            "bytes_unreadable": str(report.bytes_unreadable),
            "end_log_time_ns": str(report.end_log_time_ns),
            "stopped_at": report.stopped_at,
        },
    )
    writer.finish()
