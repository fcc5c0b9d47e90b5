"""``flightloop log``: look into, export and recover recordings.

``flightloop log info LOG [--events]``   what a log holds: run, topics, counts, losses, attachments;
                                         with ``--events`` the run's Events (touchdowns, autopilot, ...)
``flightloop log export LOG DIR``        one CSV per topic (:mod:`recordings.export`)
``flightloop log recover DAMAGED OUT``   a valid MCAP from a damaged one (:mod:`recordings.recover`)
``flightloop log identify LOG --script SCRIPT``   the pilot of a tracking run, human or synthetic: its
                                         describing function, the open loop, the crossover
                                         (:mod:`recordings.identify`)
``flightloop log pio LOG``               a pilot-induced oscillation in any flight: category, frequency,
                                         amplitude, rate limiting (:mod:`recordings.pio`)

A bad, truncated or foreign file ends with a one-line error naming it and exit code 2; so does a log
whose schema version this flightloop cannot read (``info`` prints what the log holds first). Messages
of an earlier schema version are upgraded on read (:mod:`recordings.upgrade`): ``info`` and ``export``
say how many.
"""

from __future__ import annotations

import argparse
import os

import msgspec

from recordings.reader import RecordingError, read_attachments, read_messages, read_summary
from recordings.upgrade import Upgrader, version_label
from simulator import messages


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the ``info``, ``export``, ``recover``, ``identify`` and ``pio`` sub-commands to ``parser``."""
    sub = parser.add_subparsers(dest="log_command", required=True, metavar="SUBCOMMAND")
    info = sub.add_parser("info", help="what a log holds", description="What a log holds.")
    info.add_argument("log", metavar="LOG")
    info.add_argument(
        "--events", action="store_true", help="also list the run's Events: sim time, kind, text"
    )
    export = sub.add_parser("export", help="one CSV per topic", description="Export a log to CSV.")
    export.add_argument("log", metavar="LOG")
    export.add_argument("directory", metavar="DIR")
    recover = sub.add_parser(
        "recover", help="a valid MCAP from a damaged one", description="Recover a damaged or cut-off log."
    )
    recover.add_argument("damaged", metavar="DAMAGED.mcap")
    recover.add_argument("out", metavar="OUT.mcap")
    identify = sub.add_parser(
        "identify",
        help="identify the pilot of a tracking run",
        description="The pilot's describing function, the disturbance open loop and its crossover, from a "
        "log and the pilot script whose sum-of-sines input on a stick axis was the forcing.",
    )
    identify.add_argument("log", metavar="LOG")
    identify.add_argument("--script", required=True, help="the run's pilot script (path or shipped name)")
    identify.add_argument("--axis", default="pitch", help="task axis: pitch or roll (default pitch)")
    identify.add_argument("--run-in", type=float, default=5.0, metavar="S", help="s after the forcing starts")
    identify.add_argument(
        "--measurement-time", type=float, default=81.92, metavar="S",
        help="s; the forcing's lines must be whole multiples of 2π over it (default 81.92)",
    )  # fmt: skip
    identify.add_argument("--json", action="store_true", help="print the result as JSON")
    pio = sub.add_parser(
        "pio",
        help="search a flight for a pilot-induced oscillation",
        description="Search a recorded flight for a PIO on one axis: category I, or II with the "
        "surface's actuator rate limited; the aircraft's linear response tells a PIO from a disturbance "
        "the pilot rejects.",
    )
    pio.add_argument("log", metavar="LOG")
    pio.add_argument("--axis", default="pitch", help="pitch or roll (default pitch)")
    pio.add_argument("--from", dest="start", type=float, default=None, metavar="S", help="sim time, s")
    pio.add_argument("--to", dest="end", type=float, default=None, metavar="S", help="sim time, s")
    pio.add_argument(
        "--amplitude", type=float, default=2.0, metavar="DEG",
        help="smallest attitude oscillation taken as a PIO, deg (default 2)",
    )  # fmt: skip
    pio.add_argument(
        "--phase-tolerance", type=float, default=None, metavar="DEG",
        help="how far from 180 deg behind the pilot's input the attitude may be, deg (default 60 with "
        "the loop test, 40 without it: a synchronous pilot)",
    )  # fmt: skip
    pio.add_argument("--json", action="store_true", help="print the result as JSON")


def info_lines(path: str) -> tuple[list[str], RecordingError | None]:
    """The lines ``flightloop log info`` prints, and the error of a schema version it cannot read."""
    summary = read_summary(path)
    duration_s = (summary.end_log_time_ns - summary.start_log_time_ns) * 1e-9
    lines = [
        f"{path}: {os.path.getsize(path) / 1e6:.2f} MB, {summary.message_count} messages, "
        f"sim time {summary.start_log_time_ns * 1e-9:.3f} .. {summary.end_log_time_ns * 1e-9:.3f} s "
        f"({duration_s:.3f} s)"
    ]
    run_info = summary.metadata.get("run_info")
    if run_info:
        lines.append("run: " + ", ".join(f"{k}={v}" for k, v in run_info.items() if k not in ("t_ns", "seq")))
    elif "flightloop" not in summary.metadata:
        lines.append("not a flightloop recording (no 'flightloop' metadata)")
    for topic, channel in sorted(summary.channels.items()):
        rate = channel.message_count / duration_s if duration_s > 0 else 0.0
        lines.append(
            f"  {topic}: {channel.message_count} ({rate:.1f}/s), "
            f"{channel.schema_name or 'no schema'}{version_label(channel.schema_name, channel.schema_data)} "
            f"[{channel.message_encoding}]"
        )
    stats = summary.metadata.get("recorder_stats")
    if stats:
        lines.append(
            f"recorder: {stats.get('written_total')} written, {stats.get('lost_total')} lost, "
            f"{stats.get('malformed_total')} malformed, run ended: {stats.get('run_ended')}"
        )
    if "recovery" in summary.metadata:
        recovery = summary.metadata["recovery"]
        lines.append(f"recovered from {recovery['source']}: stopped at {recovery['stopped_at']}")
    for name, media_type, data in read_attachments(path):
        lines.append(f"attachment: {name} ({media_type}, {len(data)} B)")
    try:
        upgrader = Upgrader(path)
    except RecordingError as error:
        return lines, error
    if upgrader.channels:
        for _message in upgrader.read(log_time_order=False):
            pass
        lines += [f"upgraded on read: {line}" for line in upgrader.report_lines()]
    return lines, None


def event_lines(path: str) -> list[str]:
    """The log's Events (topics ending in ``/events``), a line each in log order: sim time, kind, text; a
    message that is not a valid Event is a line saying so, and the rest are still listed."""
    lines = ["events:"]
    for topic, log_time_ns, _, data in read_messages(path):
        if not topic.endswith("/events"):
            continue
        try:
            event = messages.decode(data, messages.Event)
        except msgspec.MsgspecError as error:
            lines.append(f"  {log_time_ns * 1e-9:10.3f} s (not a valid Event on {topic}: {error})")
            continue
        text = f": {event.text}" if event.text else ""
        lines.append(f"  {event.t_ns * 1e-9:10.3f} s {event.kind}{text}")
    return lines


def run(args: argparse.Namespace) -> int:
    """Run a ``flightloop log`` sub-command; RecordingError (a ValueError) is the CLI's one-line error."""
    if args.log_command == "info":
        lines, error = info_lines(args.log)
        if args.events and error is None:
            lines += event_lines(args.log)
        print("\n".join(lines))
        if error is not None:
            raise error
    elif args.log_command == "export":
        from recordings.dataset import load
        from recordings.export import export_csv

        recording = load(args.log)
        try:
            files = export_csv(recording, args.directory)
        except OSError as error:
            raise RecordingError(f"{args.directory}: cannot write: {error.strerror or error}") from None
        for line in recording.upgrades:
            print(f"upgraded on read: {line}")
        print(f"wrote {len(files)} CSV file(s) to {args.directory}: {', '.join(f.name for f in files)}")
    elif args.log_command == "identify":
        import json

        from recordings import identify

        result = identify.identify_log(args.log, args.script, args.axis, args.run_in, args.measurement_time)
        print(json.dumps(identify.as_dict(result), indent=1) if args.json else identify.table(result))
    elif args.log_command == "pio":
        import json

        from recordings import pio

        result = pio.find_pio(args.log, args.axis, args.start, args.end, args.amplitude, args.phase_tolerance)
        print(json.dumps(pio.as_dict(result), indent=1) if args.json else pio.text(result))
    else:
        from recordings.recover import recover

        report = recover(args.damaged, args.out)
        state = "was complete" if report.complete else f"was cut off ({report.stopped_at})"
        print(
            f"recovered {report.messages} messages in {report.chunks_kept} chunk(s) up to sim time "
            f"{report.end_log_time_ns * 1e-9:.3f} s into {report.out}; {args.damaged} {state}; "
            f"{report.chunks_corrupt} corrupt chunk(s), {report.bytes_unreadable} B unreadable"
        )
    return 0
