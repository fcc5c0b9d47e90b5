"""The MCAP recorder node: every message of a run, byte for byte, into one MCAP file.

The node subscribes to ``flightloop/<run>/**`` *before* it announces itself (liveliness token
``flightloop/<run>/@node/recorder``), so a sim that waits for the recorder's token loses nothing.

Each topic key becomes one MCAP channel (message encoding ``json``) whose schema is the JSON Schema
generated from :data:`simulator.messages.TOPICS` (schema encoding ``jsonschema``, schema name = the
message class name); a topic not in ``TOPICS`` is still recorded, on a schema-less channel, and
counted. Per message: ``log_time`` = the message's sim time ``t_ns`` (ns), ``publish_time`` = wall
time at reception (Unix time, ns), ``sequence`` = the message's ``seq`` (mod 2**32), data = exactly
the payload bytes received. A payload that is not JSON or has no valid ``t_ns``/``seq`` is recorded
too, with ``log_time`` = the last good sim time, and counted as malformed.

Threads: Zenoh's callback only stamps the wall time, copies the payload and appends it to an
unbounded FIFO; one writer thread owns the (not thread-safe) MCAP writer, so chunk compression
never stalls Zenoh's receive thread. A jump in ``seq`` on a topic counts the missing messages as
lost, and the writer publishes a rate-limited ``Event(kind="recorder_lost")`` on the run's
``events`` topic.

The recorder closes the file (a valid MCAP with summary and indexes) and exits when it has recorded
the run's ``RUN_ENDED`` event, on SIGINT/SIGTERM, or after ``--duration`` seconds of wall time.
Exit codes: 0 closed normally, 1 bus or write failure, 2 unwritable output path or bad arguments.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import queue
import signal
import sys
import threading
import time
from dataclasses import dataclass
from importlib import metadata as importlib_metadata
from typing import IO, Any, Final

import msgspec
from mcap.writer import CompressionType, Writer

from recordings import attachments, foxglove
from recordings.rotation import PartFiles
from simulator import bus
from simulator.messages import (
    RUN_ENDED,
    TOPICS,
    Event,
    RunInfo,
    decode,
    encode,
    json_schema,
    stamp_of,
)

RECORDER_VERSION: Final = "0.1.0"
"""Version of the recorder's file layout (channels, metadata names), written into every file."""

NODE_NAME: Final = "recorder"
"""The name under which the recorder announces itself on the run."""

LOST_EVENT_KIND: Final = "recorder_lost"
"""``Event.kind`` the recorder publishes when it sees a gap in a topic's ``seq``."""

LOST_EVENT_MIN_INTERVAL_S: Final = 1.0
"""At most one ``recorder_lost`` event per this many seconds of wall time; gaps in between add up."""

METADATA_START: Final = "flightloop"
METADATA_RUN_INFO: Final = "run_info"
METADATA_STATS: Final = "recorder_stats"

CHUNK_SIZE_BYTES: Final = 1 << 20
"""Uncompressed size at which the MCAP writer closes a chunk (zstd-compressed)."""

POLL_INTERVAL_S: Final = 0.1
"""How often the idle writer thread checks the open chunk's age and pending loss reports."""

CHUNK_INTERVAL_S: Final = 0.5
"""Wall time after which an open chunk is closed and flushed to the OS, whatever its size."""

_MAX_U64: Final = (1 << 64) - 1


def _package_version() -> str:
    try:
        return importlib_metadata.version("flightloop")
    except importlib_metadata.PackageNotFoundError:
        return "unknown"


@dataclass
class TopicStats:
    """What the recorder has seen on one topic key (counts of messages)."""

    written: int = 0
    lost: int = 0
    """Messages missing according to jumps in ``seq``."""
    malformed: int = 0
    """Payloads recorded without a valid ``t_ns``/``seq`` (not JSON, fields missing or bad)."""
    out_of_order: int = 0
    """Messages whose ``seq`` was not above the previous one (duplicate, reorder, or a restart)."""
    last_seq: int | None = None
    last_t_ns: int | None = None


class McapRecorder:
    """Writes bus messages into an open MCAP stream. Not thread-safe: call it from one thread.

    ``stream`` is a binary file opened for writing; the recorder does not close it. Crash safety: a
    chunk is closed and handed to the OS (``flush``) when it reaches :data:`CHUNK_SIZE_BYTES` or
    when its first message is ``chunk_interval_s`` of wall time old, whichever comes first (checked
    on every write and by :meth:`poll`), so a killed process leaves every chunk older than that in
    the file (no ``fsync``: the OS writes its page cache even if the process dies; only a power cut
    can lose more). :meth:`rotate` closes the file and carries on in a new one.

    ``foxglove`` adds the derived channels of :mod:`recordings.foxglove` (the aircraft's pose) for
    every State.
    """

    def __init__(
        self,
        stream: IO[bytes],
        run: str,
        bus_endpoint: str = "",
        out_path: str = "",
        chunk_interval_s: float = CHUNK_INTERVAL_S,
        foxglove: bool = True,
    ) -> None:
        self.run = run
        self.events_key = bus.key(run, "events")
        self.run_key = bus.key(run, "run")
        self.state_key = bus.key(run, "state")
        self._prefix = bus.key(run, "")
        self._bus_endpoint = bus_endpoint
        self._chunk_interval_s = chunk_interval_s
        self._foxglove = foxglove
        self.stats: dict[str, TopicStats] = {}
        self.unknown_topics: set[str] = set()
        self.run_info: dict[str, str] | None = None
        self._run_info_raw: dict[str, Any] | None = None
        self.run_ended = False
        self.last_t_ns = 0
        """Latest good sim time seen on any topic, ns."""
        self.pending_lost = 0
        """Lost messages seen since the last :meth:`take_pending_lost`."""
        self.derived_failures = 0
        """States from which no Foxglove pose could be derived."""
        self.start_wall_ns = time.time_ns()
        self.part = 0
        """Index of the file being written (0, 1, ... as :meth:`rotate` is called)."""
        self._closed = False
        self._start_file(stream, out_path)

    def _start_file(self, stream: IO[bytes], out_path: str) -> None:
        self._stream = stream
        self._writer = Writer(stream, chunk_size=CHUNK_SIZE_BYTES, compression=CompressionType.ZSTD)
        self._writer.start(profile="", library=f"flightloop-recorder {RECORDER_VERSION}")
        self._schema_ids: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self._chunk_opened: float | None = None
        self.part_started = time.monotonic()
        self._writer.add_metadata(
            METADATA_START,
            {
                "recorder_version": RECORDER_VERSION,
                "flightloop_version": _package_version(),
                "run": self.run,
                "bus": self._bus_endpoint,
                "out": out_path,
                "part": str(self.part),
                "start_wall_ns": str(self.start_wall_ns),
                "part_start_wall_ns": str(time.time_ns()),
                "chunk_interval_s": str(self._chunk_interval_s),
                "log_time": "sim time t_ns, ns",
                "publish_time": "wall time at reception, Unix ns",
            },
        )
        self._stream.flush()
        if self._run_info_raw is not None:
            self._write_run_info()

    @property
    def stream(self) -> IO[bytes]:
        """The file being written now."""
        return self._stream

    @property
    def bytes_written(self) -> int:
        """Bytes in the current file so far (chunks not yet closed excluded)."""
        return self._stream.tell()

    def rotate(self, stream: IO[bytes], out_path: str = "") -> None:
        """Finish the current file (valid, with summary) and carry on writing into ``stream``."""
        self._finish_file()
        self.part += 1
        self._start_file(stream, out_path)

    def poll(self) -> None:
        """Close the open chunk if it is ``chunk_interval_s`` old (call at least every ~0.1 s)."""
        if self._chunk_opened is not None and time.monotonic() - self._chunk_opened >= self._chunk_interval_s:
            self._writer.flush()
            self._chunk_opened = None

    def _add(self, channel_id: int, log_time: int, payload: bytes, publish_time: int, sequence: int) -> None:
        if self._chunk_opened is None:
            self._chunk_opened = time.monotonic()
        self._writer.add_message(channel_id, log_time, payload, publish_time, sequence)

    def _register(self, topic_key: str, name: str | None, schema: dict[str, Any] | None) -> int:
        schema_id = 0
        if name is not None and schema is not None:
            schema_id = self._schema_ids.get(name, 0)
            if not schema_id:
                data = json.dumps(schema, sort_keys=True).encode()
                schema_id = self._writer.register_schema(name=name, encoding="jsonschema", data=data)
                self._schema_ids[name] = schema_id
        channel_id = self._writer.register_channel(
            topic=topic_key, message_encoding="json", schema_id=schema_id
        )
        self._channels[topic_key] = channel_id
        return channel_id

    def _write_derived(self, payload: bytes, t_ns: int, publish_time_ns: int, seq: int) -> None:
        try:
            derived = foxglove.pose_messages(payload)
        except (msgspec.DecodeError, msgspec.ValidationError, ValueError):
            self.derived_failures += 1
            return
        for topic, data in derived.items():
            channel_id = self._channels.get(topic)
            if channel_id is None:
                schema_name, struct = foxglove.SCHEMAS[topic]
                channel_id = self._register(topic, schema_name, foxglove.json_schema(struct))
            self._add(channel_id, t_ns, data, publish_time_ns, seq)

    def _channel_for(self, topic_key: str) -> tuple[int, TopicStats]:
        channel_id = self._channels.get(topic_key)
        if channel_id is not None:
            return channel_id, self.stats[topic_key]
        topic = topic_key[len(self._prefix) :] if topic_key.startswith(self._prefix) else topic_key
        message_type = TOPICS.get(topic)
        if message_type is None:
            self.unknown_topics.add(topic_key)
            channel_id = self._register(topic_key, None, None)
        else:
            channel_id = self._register(topic_key, message_type.__name__, json_schema(message_type))
        stats = self.stats.setdefault(topic_key, TopicStats())
        return channel_id, stats

    def write(self, topic_key: str, payload: bytes, publish_time_ns: int) -> None:
        """Record one message received on ``topic_key`` at wall time ``publish_time_ns`` (Unix ns)."""
        channel_id, stats = self._channel_for(topic_key)
        try:
            stamp = stamp_of(payload)
            t_ns, seq = stamp.t_ns, stamp.seq
            if not (0 <= t_ns <= _MAX_U64 and seq >= 0):
                raise ValueError("t_ns or seq out of range")
        except (msgspec.DecodeError, msgspec.ValidationError, ValueError):
            stats.malformed += 1
            log_time = stats.last_t_ns if stats.last_t_ns is not None else self.last_t_ns
            self._add(channel_id, log_time, payload, publish_time_ns, 0)
            stats.written += 1
            self.poll()
            return
        self._add(channel_id, t_ns, payload, publish_time_ns, seq & 0xFFFFFFFF)
        stats.written += 1
        stats.last_t_ns = t_ns
        if t_ns > self.last_t_ns:
            self.last_t_ns = t_ns
        track_seq = True
        if topic_key == self.events_key:
            track_seq = self._on_event(payload)
        elif topic_key == self.run_key:
            self._on_run_info(payload)
        elif topic_key == self.state_key and self._foxglove:
            self._write_derived(payload, t_ns, publish_time_ns, seq & 0xFFFFFFFF)
        if track_seq:
            if stats.last_seq is not None:
                expected = stats.last_seq + 1
                if seq > expected:
                    stats.lost += seq - expected
                    self.pending_lost += seq - expected
                elif seq < expected:
                    stats.out_of_order += 1
            stats.last_seq = seq
        self.poll()

    def _on_event(self, payload: bytes) -> bool:
        """Handle an event; return whether its ``seq`` belongs to the sim's sequence."""
        try:
            event = decode(payload, Event)
        except (msgspec.DecodeError, msgspec.ValidationError):
            return True
        if event.kind == RUN_ENDED:
            self.run_ended = True
        # Our own loss reports carry the recorder's sequence, not the sim's: keep them out.
        return event.kind != LOST_EVENT_KIND

    def _on_run_info(self, payload: bytes) -> None:
        """Keep the run's description and write it, with the run's files, into the file at once."""
        try:
            decode(payload, RunInfo)
            raw = msgspec.json.decode(payload)
        except (msgspec.DecodeError, msgspec.ValidationError):
            return
        self._run_info_raw = raw
        self.run_info = {name: str(value) for name, value in raw.items()}
        self._write_run_info()

    def _write_run_info(self) -> None:
        assert self._run_info_raw is not None and self.run_info is not None
        found, notes = attachments.run_attachments(self._run_info_raw)
        self._writer.add_metadata(METADATA_RUN_INFO, {**self.run_info, **notes})
        for attachment in found:
            self._writer.add_attachment(
                time.time_ns(), self.last_t_ns, attachment.name, attachment.media_type, attachment.data
            )
        self._stream.flush()

    def take_pending_lost(self) -> int:
        """Return the lost-message count not yet reported, and reset it."""
        lost, self.pending_lost = self.pending_lost, 0
        return lost

    @property
    def written_total(self) -> int:
        return sum(s.written for s in self.stats.values())

    @property
    def lost_total(self) -> int:
        return sum(s.lost for s in self.stats.values())

    @property
    def malformed_total(self) -> int:
        return sum(s.malformed for s in self.stats.values())

    def summary_record(self) -> dict[str, str]:
        """The ``recorder_stats`` metadata: totals, then ``<topic key>.<count>`` per topic."""
        record = {
            "written_total": str(self.written_total),
            "lost_total": str(self.lost_total),
            "malformed_total": str(self.malformed_total),
            "unknown_topics": ",".join(sorted(self.unknown_topics)),
            "run_ended": str(self.run_ended).lower(),
            "foxglove_failures": str(self.derived_failures),
            "parts": str(self.part + 1),
            "stop_wall_ns": str(time.time_ns()),
        }
        for topic_key, stats in sorted(self.stats.items()):
            for field in ("written", "lost", "malformed", "out_of_order"):
                record[f"{topic_key}.{field}"] = str(getattr(stats, field))
        return record

    def report_lines(self) -> list[str]:
        """Human-readable per-topic counts, one line per topic, then a total line."""
        lines = [
            f"recorder: {key}: {s.written} written, {s.lost} lost, {s.malformed} malformed"
            + (f", {s.out_of_order} out of order" if s.out_of_order else "")
            + (" (unknown topic)" if key in self.unknown_topics else "")
            for key, s in sorted(self.stats.items())
        ]
        lines.append(
            f"recorder: total {self.written_total} written, {self.lost_total} lost, "
            f"{self.malformed_total} malformed"
        )
        return lines

    def _finish_file(self) -> None:
        self._writer.add_metadata(METADATA_STATS, self.summary_record())
        self._writer.finish()
        self._stream.flush()
        with contextlib.suppress(OSError, ValueError, AttributeError):  # not a real file: nothing to sync
            os.fsync(self._stream.fileno())

    def close(self) -> None:
        """Write the closing metadata, the summary and the footer, and fsync the file. Idempotent."""
        if self._closed:
            return
        self._closed = True
        self._finish_file()


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the recorder's own options (``--out``, ``--duration``, splitting, Foxglove) to ``parser``.

    The CLI adds ``--bus`` (endpoint) and ``--run`` (run name) itself.
    """
    parser.add_argument("--out", required=True, metavar="PATH", help="MCAP file to write (overwritten)")
    parser.add_argument(
        "--duration",
        type=float,
        default=None,
        metavar="SECONDS",
        help="stop after this much wall time, s (default: until the run ends or a signal)",
    )
    parser.add_argument(
        "--split-size", type=float, default=None, metavar="MB", help="start a new file every MB (10^6 bytes)"
    )
    parser.add_argument(
        "--split-time", type=float, default=None, metavar="S", help="start a new file every S s of wall time"
    )
    parser.add_argument(
        "--no-foxglove", action="store_true", help="do not derive the Foxglove pose channels from State"
    )


def _err(text: str) -> None:
    print(f"recorder: {text}", file=sys.stderr, flush=True)


class RecorderNode:
    """The recorder on the bus: Zenoh's callback queues, one writer thread owns the McapRecorder.

    The callback only stamps the wall time and queues the payload (an unbounded FIFO), so chunk
    compression never stalls Zenoh's receive thread. Loss reports are published by the writer
    thread, rate-limited; at close any report still pending is published and recorded too.
    """

    def __init__(
        self, recorder: McapRecorder, session: Any, run: str, parts: PartFiles | None = None
    ) -> None:
        self.recorder = recorder
        self.parts = parts or PartFiles(out="")
        self.stop = threading.Event()
        self.reasons: list[str] = []
        self.failure: BaseException | None = None
        self.peak_backlog = 0
        self._fifo: queue.SimpleQueue[tuple[str, bytes, int] | None] = queue.SimpleQueue()
        self._lost_publisher = session.declare_publisher(bus.key(run, "events"))
        self._lost_seq = 0
        self._lost_unreported = 0
        self._last_report = -float("inf")
        self._writer = threading.Thread(target=self._write_loop, name="recorder-writer", daemon=True)
        self._writer.start()
        self._subscriber = session.declare_subscriber(bus.key(run, "**"), self._on_sample)

    def request_stop(self, why: str) -> None:
        """Ask the node to close the file and stop, noting why."""
        if not self.stop.is_set():
            self.reasons.append(why)
            self.stop.set()

    def _on_sample(self, sample: Any) -> None:
        self._fifo.put((str(sample.key_expr), sample.payload.to_bytes(), time.time_ns()))

    def _write_loop(self) -> None:
        while True:
            try:
                item = self._fifo.get(timeout=POLL_INTERVAL_S)
            except queue.Empty:
                item = ()
            if item is None:
                return
            if self.failure is not None:
                continue
            try:
                if item:
                    self.recorder.write(*item)
                else:
                    self.recorder.poll()
                    self._report_lost()
                    continue
                self._maybe_rotate()
            except Exception as error:  # a full disk, a closed stream: keep the cause, stop cleanly
                self.failure = error
                self.request_stop("write failure")
                continue
            if self.recorder.run_ended:
                self.request_stop("run ended")
            if self.recorder.pending_lost:
                self._report_lost()
            self.peak_backlog = max(self.peak_backlog, self._fifo.qsize())

    def _maybe_rotate(self) -> None:
        recorder = self.recorder
        if not self.parts.splitting:
            return
        if self.parts.due(recorder.bytes_written, time.monotonic() - recorder.part_started):
            old = recorder.stream
            index = recorder.part + 1
            recorder.rotate(self.parts.open(index), self.parts.path(index))
            old.close()
            print(f"recorder: writing {self.parts.path(index)}", flush=True)

    def _loss_event(self, force: bool) -> bytes | None:
        """The encoded loss event when one is due (at most one per interval, unless ``force``)."""
        self._lost_unreported += self.recorder.take_pending_lost()
        now = time.monotonic()
        if not self._lost_unreported or (not force and now - self._last_report < LOST_EVENT_MIN_INTERVAL_S):
            return None
        lost, self._lost_unreported = self._lost_unreported, 0
        self._last_report = now
        text = f"recorder saw {lost} message(s) missing (seq gaps); {self.recorder.lost_total} lost in total"
        _err(text)
        event = Event(t_ns=self.recorder.last_t_ns, seq=self._lost_seq, kind=LOST_EVENT_KIND, text=text)
        self._lost_seq += 1
        return encode(event)

    def _publish(self, payload: bytes) -> None:
        try:
            self._lost_publisher.put(payload)
        except Exception as error:  # the bus going away must not lose the file
            _err(f"cannot publish {LOST_EVENT_KIND} event: {error}")

    def _report_lost(self) -> None:
        payload = self._loss_event(force=False)
        if payload is not None:
            self._publish(payload)

    def close(self) -> None:
        """Stop receiving, write what is queued, record the last loss report, close the file."""
        self._subscriber.undeclare()
        self._fifo.put(None)
        self._writer.join()
        try:
            final_report = self._loss_event(force=True) if self.failure is None else None
            if final_report is not None:
                # The subscriber is gone: record the published report directly, so the log holds
                # every loss report that went out.
                self._publish(final_report)
                self.recorder.write(self.recorder.events_key, final_report, time.time_ns())
            self.recorder.close()
        except Exception as error:
            self.failure = self.failure or error


def run(args: argparse.Namespace) -> int:
    """Run the recorder node until the run ends, a signal, or ``args.duration``; return the exit code.

    ``args`` carries ``bus`` (endpoint), ``run`` (run name), ``out`` (path) and optionally
    ``duration`` (wall time, s), ``split_size`` (MB), ``split_time`` (s) and ``no_foxglove``.
    """
    duration: float | None = getattr(args, "duration", None)
    split_size: float | None = getattr(args, "split_size", None)
    split_time: float | None = getattr(args, "split_time", None)
    try:
        run_name = bus.check_run_name(args.run)
    except bus.BusError as error:
        _err(str(error))
        return 2
    for option, value in (
        ("--duration", duration),
        ("--split-size", split_size),
        ("--split-time", split_time),
    ):
        if value is not None and not (math.isfinite(value) and value > 0):
            _err(f"{option} must be a positive number, got {value}")
            return 2
    size_bytes = None if split_size is None else max(1, round(split_size * 1e6))
    parts = PartFiles(args.out, size_bytes, split_time)
    out = parts.path(0)
    try:
        stream = parts.open(0)
    except OSError as error:
        _err(f"cannot write {out}: {error.strerror or error}")
        return 2
    try:
        recorder = McapRecorder(
            stream,
            run_name,
            bus_endpoint=args.bus,
            out_path=out,
            foxglove=not getattr(args, "no_foxglove", False),
        )
    except OSError as error:
        stream.close()
        _err(f"cannot write {out}: {error.strerror or error}")
        return 2
    try:
        return _record(recorder, parts, args.bus, run_name, duration)
    finally:
        recorder.stream.close()


def _record(
    recorder: McapRecorder, parts: PartFiles, endpoint: str, run_name: str, duration: float | None
) -> int:
    out = parts.path(0)
    try:
        session = bus.open_session(endpoint)
    except bus.BusError as error:
        _err(str(error))
        recorder.close()
        return 1
    node = RecorderNode(recorder, session, run_name, parts)
    previous_handlers: dict[int, Any] = {}
    with contextlib.suppress(ValueError):  # not in the main thread: no signal handlers
        for signum in (signal.SIGINT, signal.SIGTERM):
            previous_handlers[signum] = signal.signal(
                signum, lambda number, _frame: node.request_stop(signal.Signals(number).name)
            )
    token = bus.announce(session, run_name, NODE_NAME)  # after the subscriber: see the module doc
    print(f"recorder: writing {out}", flush=True)
    try:
        if not node.stop.wait(duration):
            node.request_stop(f"duration {duration} s")
    finally:
        node.close()
        for signum, handler in previous_handlers.items():
            signal.signal(signum, handler)
        with contextlib.suppress(Exception):
            token.undeclare()
        with contextlib.suppress(Exception):
            session.close()
    for line in recorder.report_lines():
        print(line, file=sys.stderr)
    _err(f"peak writer backlog {node.peak_backlog} message(s)")
    if node.failure is not None:
        error = node.failure
        detail = error.strerror if isinstance(error, OSError) and error.strerror else str(error)
        _err(f"failed writing {recorder.stream.name if hasattr(recorder.stream, 'name') else out}: {detail}")
        return 1
    closed = out if recorder.part == 0 else f"{out} .. {parts.path(recorder.part)}"
    _err(f"closed {closed} ({', '.join(node.reasons) or 'stopped'})")
    return 0
