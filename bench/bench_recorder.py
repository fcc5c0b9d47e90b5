"""Throughput of the recorder node (a figure to read, not a test): ``python bench/bench_recorder.py``.

Publishes pre-encoded State messages from this process with congestion control BLOCK (or DROP), either as fast
as possible or paced at ``--rate`` msg/s, for ``--seconds``; then RUN_ENDED. Reads the file back and
prints: messages sent / recorded / lost, the publish rate, the recorder's reception rate (first to
last publish_time in the file), its end-to-end rate (first reception to file closed) and the peak
backlog of its writer FIFO.

    .venv/bin/python bench/bench_recorder.py --seconds 4
    .venv/bin/python bench/bench_recorder.py --seconds 4 --rate 10000 --drop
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


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seconds", type=float, default=4.0, help="publishing time, s")
    parser.add_argument("--rate", type=float, default=0.0, help="paced rate, msg/s (0: as fast as possible)")
    parser.add_argument("--drop", action="store_true", help="publish with congestion control DROP")
    args = parser.parse_args()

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
