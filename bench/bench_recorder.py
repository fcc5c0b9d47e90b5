"""Throughput of the recorder node (a figure to read, not a test): ``python bench/bench_recorder.py``.

Publishes pre-encoded State messages from this process with congestion control BLOCK (or DROP), either as fast
as possible or paced at ``--rate`` msg/s, for ``--seconds``; then RUN_ENDED. Reads the file back and
prints: messages sent / recorded / lost, the publish rate, the recorder's reception rate (first to
last publish_time in the file), its end-to-end rate (first reception to file closed) and the peak
backlog of its writer FIFO.

    .venv/bin/python bench/bench_recorder.py --seconds 4
    .venv/bin/python bench/bench_recorder.py --seconds 4 --rate 10000 --drop

``--fly-cpu`` instead measures the recorder's CPU from /proc over 10 s of a real-time
``flightloop fly --headless --rate 1000 --record`` (all topics, Foxglove channels on), beside the sim
process's own CPU in the same window:

    .venv/bin/python bench/bench_recorder.py --fly-cpu
"""

from __future__ import annotations

import argparse
import os
import re
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import zenoh

from recordings.reader import read_messages, read_summary
from simulator import bus
from simulator.aircraft import load_aircraft
from simulator.messages import RUN_ENDED, Event, encode
from simulator.sim_node import state_message
from simulator.trim import trim_straight_level

FLIGHTLOOP = [sys.executable, "-m", "simulator.cli"]


def state_payload() -> bytes:
    """A real State payload: the trimmed Navion at tick 0 (t_ns and seq are patched per message)."""
    model = load_aircraft("navion")
    trim = trim_straight_level(model)
    return encode(state_message(model, trim.state, trim.controls, 0, 2_000_000))


def _cpu_s(pid: int) -> float:
    """User + system CPU time of a process so far, s (from /proc/<pid>/stat)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def fly_cpu(window_s: float = 10.0) -> int:
    """Recorder CPU while a real-time 1 kHz flight is recorded; prints the figures."""
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        endpoint = f"tcp/127.0.0.1:{probe.getsockname()[1]}"
    out = Path(tempfile.mkdtemp()) / "fly.mcap"
    fly = subprocess.Popen(
        [*FLIGHTLOOP, "fly", "--headless", "--rate", "1000", "--duration", str(window_s + 4),
         "--record", str(out), "--bus", endpoint],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    time.sleep(3.0)  # started, trimmed, recorder joined
    children = Path(f"/proc/{fly.pid}/task/{fly.pid}/children").read_text().split()
    recorder = int(children[0])
    before = (_cpu_s(recorder), _cpu_s(fly.pid), time.perf_counter())
    time.sleep(window_s)
    after = (_cpu_s(recorder), _cpu_s(fly.pid), time.perf_counter())
    fly.communicate(timeout=120)
    wall = after[2] - before[2]
    summary = read_summary(out)
    stats = summary.metadata["recorder_stats"]
    print(f"fly exit {fly.returncode}; {summary.message_count} messages ({out.stat().st_size / 1e6:.1f} MB)")
    print(f"recorder CPU over {wall:.1f} s: {(after[0] - before[0]) / wall * 100:.1f} % of one core; "
          f"sim process: {(after[1] - before[1]) / wall * 100:.1f} %")  # fmt: skip
    print(f"recorder: {stats['written_total']} written, {stats['lost_total']} lost")
    return 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seconds", type=float, default=4.0, help="publishing time, s")
    parser.add_argument("--rate", type=float, default=0.0, help="paced rate, msg/s (0: as fast as possible)")
    parser.add_argument("--drop", action="store_true", help="publish with congestion control DROP")
    parser.add_argument("--fly-cpu", action="store_true", help="recorder CPU during a 1 kHz real-time flight")
    args = parser.parse_args()
    if args.fly_cpu:
        return fly_cpu()

    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        endpoint = f"tcp/127.0.0.1:{probe.getsockname()[1]}"
    run = "bench"
    out = Path(tempfile.mkdtemp()) / "bench.mcap"
    session = bus.open_session(endpoint)
    recorder = subprocess.Popen(
        [*FLIGHTLOOP, "record", "--bus", endpoint, "--run", run, "--out", str(out)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    bus.wait_for_nodes(session, run, ["recorder"], timeout_s=20)

    control = zenoh.CongestionControl.DROP if args.drop else zenoh.CongestionControl.BLOCK
    template = state_payload()
    publisher = session.declare_publisher(bus.key(run, "state"), congestion_control=control)
    sent = 0
    start = time.perf_counter()
    end = start + args.seconds
    period = 1.0 / args.rate if args.rate > 0 else 0.0
    now = start
    while now < end:
        if period:
            target = start + sent * period
            while time.perf_counter() < target:
                pass
        # t_ns and seq must be this message's: patch them into the template payload.
        payload = b'{"t_ns":%d,"seq":%d,' % (sent * 1000, sent) + template[template.index(b'"aircraft"') :]
        publisher.put(payload)
        sent += 1
        if sent % 256 == 0:
            now = time.perf_counter()
    publish_s = time.perf_counter() - start
    session.put(
        bus.key(run, "events"),
        encode(Event(t_ns=sent * 1000, seq=0, kind=RUN_ENDED)),
        congestion_control=zenoh.CongestionControl.BLOCK,
    )
    try:
        _out, err = recorder.communicate(timeout=120)
    except subprocess.TimeoutExpired:
        recorder.kill()
        recorder.communicate()
        print("recorder did not exit within 120 s of RUN_ENDED: killed")
        return 2
    session.close()

    summary = read_summary(out)
    recorded = summary.counts().get(bus.key(run, "state"), 0)
    times = [p for t, _l, p, _d in read_messages(out, log_time_order=False) if t.endswith("/state")]
    receive_s = (times[-1] - times[0]) / 1e9 if len(times) > 1 else float("nan")
    closed_s = (int(summary.metadata["recorder_stats"]["stop_wall_ns"]) - times[0]) / 1e9
    backlog = re.search(r"peak writer backlog (\d+)", err)
    print(f"publisher {control}; payload ~{len(template)} B; cores: {os.cpu_count()}")
    print(f"recorder exit code {recorder.returncode}")
    print(f"sent {sent} in {publish_s:.2f} s = {sent / publish_s:,.0f} msg/s (publisher)")
    print(f"recorded {recorded}, lost {sent - recorded}, recorder lost_total "
          f"{summary.metadata['recorder_stats']['lost_total']}")  # fmt: skip
    print(f"reception {recorded / receive_s:,.0f} msg/s over {receive_s:.2f} s; "
          f"end to end (first reception -> file closed) {recorded / closed_s:,.0f} msg/s")  # fmt: skip
    print(
        f"peak writer backlog: {backlog.group(1) if backlog else 'n/a'}; "
        f"file {out.stat().st_size / 1e6:.1f} MB"
    )
    return 0 if recorded == sent else 1


if __name__ == "__main__":
    sys.exit(main())
