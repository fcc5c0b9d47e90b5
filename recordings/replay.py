"""The replay node: a recording published on the bus with its original timing, as if live.

Every recorded message under ``flightloop/<recorded run>/`` is published, byte for byte and in log
time order, on the same topic of the run given by ``--run`` (default ``live``; give the recorded
run's name to keep the original keys). The derived Foxglove channels are not published. Timing is
deadline based: the message with sim time ``t`` is due at ``anchor_wall + (t - anchor_t) / speed``,
the anchor being set at the start and again at every resume, seek and speed change, so there is no
drift. ``--fast`` publishes as fast as possible (congestion control BLOCK, so nothing is dropped).
Messages recorded with an earlier schema version are upgraded to the current messages on load
(:mod:`recordings.upgrade`), so every consumer gets current messages; the replay says how many.

Run control: queryables ``flightloop/<run>/cmd/{pause,resume,status,seek,speed}`` (requests and
replies in :mod:`simulator.messages`, ``COMMANDS``). ``--loop`` starts again at the end; ``--start S``
begins at sim time S (s from the first message); ``--paused`` waits for a ``resume``; ``--wait-for``
waits for named nodes (e.g. ``recorder``) before the first message. The whole recording is held in memory.
"""

from __future__ import annotations

import argparse
import bisect
import contextlib
import math
import signal
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Final

import zenoh

from recordings.reader import RecordingError, read_summary
from recordings.upgrade import Upgrader
from simulator import bus
from simulator.messages import CommandReply

NODE_NAME: Final = "replay"
SPIN_S: Final = 0.0005
"""The last part of a wait is spent spinning rather than sleeping, for a sub-millisecond deadline."""


@dataclass(frozen=True)
class Recorded:
    """The messages of a recording to replay: ``(log_time_ns, topic, payload)`` sorted by time."""

    run: str
    log_times_ns: list[int]
    topics: list[str]
    """Topic below the run, e.g. ``state`` (the key is rebuilt for the target run)."""
    payloads: list[bytes]
    upgrades: tuple[str, ...] = ()
    """What was upgraded from an earlier schema version on load, one line per channel (none: nothing)."""


def load_recorded(path: str) -> Recorded:
    """The bus messages of a flightloop recording, as current messages (earlier schema versions
    upgraded); RecordingError for a bad or foreign file or a schema version this flightloop cannot read."""
    summary = read_summary(path)
    start = summary.metadata.get("flightloop")
    if start is None or "run" not in start:
        raise RecordingError(f"{path}: not a flightloop recording (no 'flightloop' metadata with its run)")
    prefix = bus.key(start["run"], "")
    times, topics, payloads = [], [], []
    upgrader = Upgrader(path)
    for topic_key, log_time, _publish, payload in upgrader.read():
        if topic_key.startswith(prefix):
            times.append(log_time)
            topics.append(topic_key[len(prefix) :])
            payloads.append(payload)
    if not times:
        raise RecordingError(f"{path}: no messages of run {start['run']!r} to replay")
    return Recorded(start["run"], times, topics, payloads, tuple(upgrader.report_lines()))


@dataclass
class PlayStats:
    """How a replay went: counts, and lateness = wall time of publishing - its deadline (s)."""

    published: int = 0
    lateness_sum_s: float = 0.0
    lateness_max_s: float = 0.0
    paced: int = 0
    """Messages published against a deadline (not in fast mode)."""
    wall_s: float = 0.0
    sim_s: float = 0.0
    """Sim time covered by the published messages, s."""

    @property
    def lateness_mean_s(self) -> float:
        return self.lateness_sum_s / self.paced if self.paced else 0.0


class Player:
    """Publishes a :class:`Recorded` through ``publish(topic, payload)``; thread-safe run control."""

    def __init__(
        self,
        recorded: Recorded,
        publish: Callable[[str, bytes], None],
        speed: float = 1.0,
        fast: bool = False,
        loop: bool = False,
        start_s: float = 0.0,
        paused: bool = False,
    ) -> None:
        if not (math.isfinite(speed) and speed > 0):
            raise ValueError(f"speed must be a positive number, not {speed}")
        self.recorded = recorded
        self._publish = publish
        self._t0 = recorded.log_times_ns[0]
        self._end_s = (recorded.log_times_ns[-1] - self._t0) * 1e-9
        self.fast = fast
        self.loop = loop
        self.stats = PlayStats()
        self._lock = threading.Condition()
        self._speed = speed
        self._paused = paused
        self._finished = False
        self._stop = False
        self._index = self._index_at(self._check_time(start_s))
        self._anchor()

    def _check_time(self, t_s: float) -> float:
        if not (math.isfinite(t_s) and 0 <= t_s <= self._end_s):
            raise ValueError(f"time {t_s} s is outside the recording (0 .. {self._end_s:.3f} s)")
        return t_s

    def _index_at(self, t_s: float) -> int:
        return bisect.bisect_left(self.recorded.log_times_ns, self._t0 + round(t_s * 1e9))

    def _anchor(self) -> None:
        """Restart the schedule at the next message, now (caller holds the lock or is __init__)."""
        index = min(self._index, len(self.recorded.log_times_ns) - 1)
        self._anchor_t_ns = self.recorded.log_times_ns[index]
        self._anchor_wall = time.perf_counter()

    def status(self) -> CommandReply:
        """The player's state now."""
        with self._lock:
            index = min(self._index, len(self.recorded.log_times_ns) - 1)
            t_s = (self.recorded.log_times_ns[index] - self._t0) * 1e-9
            return CommandReply(
                ok=True, t_s=t_s, speed=self._speed, paused=self._paused, finished=self._finished,
                end_s=self._end_s,
            )  # fmt: skip

    def pause(self) -> CommandReply:
        with self._lock:
            self._paused = True
            self._lock.notify_all()
        return self.status()

    def resume(self) -> CommandReply:
        with self._lock:
            if self._paused:
                self._paused = False
                self._anchor()
            self._lock.notify_all()
        return self.status()

    def seek(self, t_s: float) -> CommandReply:
        with self._lock:
            self._index = self._index_at(self._check_time(t_s))
            self._finished = False
            self._anchor()
            self._lock.notify_all()
        return self.status()

    def set_speed(self, speed: float) -> CommandReply:
        if not (math.isfinite(speed) and speed > 0):
            raise ValueError(f"speed must be a positive number, not {speed}")
        with self._lock:
            self._speed = speed
            self._anchor()
            self._lock.notify_all()
        return self.status()

    def stop(self) -> None:
        with self._lock:
            self._stop = True
            self._lock.notify_all()

    def _next(self) -> tuple[int, float] | None:
        """Wait until the next message is due; return (its index, its deadline) or None to finish."""
        with self._lock:
            while True:
                if self._stop:
                    return None
                if self._index >= len(self.recorded.log_times_ns):
                    if not self.loop:
                        self._finished = True
                        return None
                    self._index = 0
                    self._anchor()
                if self._paused:
                    self._lock.wait()
                    continue
                index = self._index
                if self.fast:
                    self._index += 1
                    return index, math.nan
                deadline = (
                    self._anchor_wall
                    + (self.recorded.log_times_ns[index] - self._anchor_t_ns) * 1e-9 / self._speed
                )
                remaining = deadline - time.perf_counter()
                if remaining > SPIN_S:
                    self._lock.wait(remaining - SPIN_S)
                    continue  # a command may have changed the schedule
                break
        while time.perf_counter() < deadline:
            pass
        with self._lock:
            if self._index != index or self._paused or self._stop:
                return self._next()
            self._index += 1
        return index, deadline

    def run(self) -> PlayStats:
        """Publish until the end (or forever with ``loop``) or :meth:`stop`; return the figures."""
        stats = self.stats
        with self._lock:
            self._anchor()  # the clock starts now, not when the player was made
        started = time.perf_counter()
        first = last = None
        recorded = self.recorded
        while (item := self._next()) is not None:
            index, deadline = item
            self._publish(recorded.topics[index], recorded.payloads[index])
            if not math.isnan(deadline):
                late = time.perf_counter() - deadline
                stats.paced += 1
                stats.lateness_sum_s += late
                stats.lateness_max_s = max(stats.lateness_max_s, late)
            stats.published += 1
            first = recorded.log_times_ns[index] if first is None else first
            last = recorded.log_times_ns[index]
            if last < first:  # looped
                first = last
        stats.wall_s = time.perf_counter() - started
        stats.sim_s = 0.0 if first is None or last is None else (last - first) * 1e-9
        return stats


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The replay's own options; the CLI adds ``--bus`` and ``--run`` (the run to publish on)."""
    parser.add_argument("log", metavar="LOG", help="the MCAP recording to replay")
    parser.add_argument("--speed", type=float, default=1.0, help="x real time (default 1)")
    parser.add_argument("--fast", action="store_true", help="as fast as possible (no pacing)")
    parser.add_argument("--loop", action="store_true", help="start again at the end")
    parser.add_argument("--start", type=float, default=0.0, metavar="S", help="begin at this sim time, s")
    parser.add_argument("--paused", action="store_true", help="start paused (send cmd/resume)")
    parser.add_argument(
        "--wait-for", default="", metavar="NODES", help="comma-separated nodes of the run to wait for first"
    )


def _err(text: str) -> None:
    print(f"replay: {text}", file=sys.stderr, flush=True)


def _command_handlers(player: Player) -> dict[str, bus.CommandHandler]:
    """The run-control commands a replay answers (see ``simulator.messages.COMMANDS``)."""
    return {
        "pause": lambda _request: player.pause(),
        "resume": lambda _request: player.resume(),
        "status": lambda _request: player.status(),
        "seek": lambda request: player.seek(request.t_s),
        "speed": lambda request: player.set_speed(request.speed),
    }


def run(args: argparse.Namespace) -> int:
    """Replay ``args.log`` on run ``args.run`` of bus ``args.bus``; return the exit code."""
    publishers: dict[str, Any] = {}  # declared once the bus is open
    try:
        recorded = load_recorded(args.log)
        player = Player(
            recorded,
            lambda topic, payload: publishers[topic].put(payload),
            args.speed,
            args.fast,
            args.loop,
            args.start,
            args.paused,
        )
    except (RecordingError, ValueError) as error:
        _err(str(error))
        return 2
    try:
        session = bus.open_session(args.bus)
    except bus.BusError as error:
        _err(str(error))
        return 1
    control = zenoh.CongestionControl.BLOCK
    for topic in sorted(set(recorded.topics)):
        publishers[topic] = session.declare_publisher(bus.key(args.run, topic), congestion_control=control)
    queryables = bus.serve_commands(session, args.run, _command_handlers(player))
    token = bus.announce(session, args.run, NODE_NAME)
    previous = {sig: signal.signal(sig, lambda *_: player.stop()) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        wanted = [name.strip() for name in args.wait_for.split(",") if name.strip()]
        bus.wait_for_nodes(session, args.run, wanted, timeout_s=30.0)
        count = len(recorded.payloads)
        for line in recorded.upgrades:
            print(f"replay: upgraded {line}", flush=True)
        print(f"replay: {args.log} (run {recorded.run!r}, {count} messages) on run {args.run!r}", flush=True)
        stats = player.run()
    except bus.BusError as error:
        _err(str(error))
        return 1
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        for queryable in queryables:
            with contextlib.suppress(Exception):
                queryable.undeclare()
        with contextlib.suppress(Exception):
            token.undeclare()
        with contextlib.suppress(Exception):
            session.close()
    factor = stats.sim_s / stats.wall_s if stats.wall_s > 0 else math.inf
    _err(
        f"published {stats.published} messages, {stats.sim_s:.3f} s sim time in {stats.wall_s:.3f} s wall "
        f"({factor:.1f}x real time, {stats.published / max(stats.wall_s, 1e-9):,.0f} msg/s); lateness mean "
        f"{stats.lateness_mean_s * 1e6:.0f} us, max {stats.lateness_max_s * 1e6:.0f} us"
    )
    return 0
