"""Replay speed and timing error (figures to read, not a test): ``python bench/bench_replay.py``.

Records a real fast flight (``flightloop fly --headless --fast``, 1000 Hz, ``--seconds`` of sim time),
then replays it twice onto a real bus with a subscriber in this process counting every message:

* ``--fast``: messages/s and x real time, as received by the subscriber (first to last reception);
* ``--speed 1`` (real time): timing error of each State = (wall time received - first reception)
  - (sim time - first sim time) / speed; mean, max and its drift (last message) are printed.

    .venv/bin/python bench/bench_replay.py --seconds 10
"""

from __future__ import annotations

import argparse
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from simulator import bus
from simulator.messages import stamp_of

FLIGHTLOOP = [sys.executable, "-m", "simulator.cli"]


def _endpoint() -> str:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return f"tcp/127.0.0.1:{probe.getsockname()[1]}"


def _replay(log: Path, endpoint: str, extra: list[str]) -> tuple[list[tuple[int, float]], float]:
    """Replay ``log`` on run ``bench``; return (sim t_ns, wall s) per State received, and wall s."""
    session = bus.open_session(endpoint)
    received: list[tuple[int, float]] = []
    count = [0]

    def on_sample(sample) -> None:
        count[0] += 1
        if str(sample.key_expr).endswith("/state"):
            received.append((stamp_of(sample.payload.to_bytes()).t_ns, time.perf_counter()))

    subscriber = session.declare_subscriber(bus.key("bench", "**"), on_sample)
    token = bus.announce(session, "bench", "probe")
    started = time.perf_counter()
    result = subprocess.run(
        [*FLIGHTLOOP, "replay", str(log), "--run", "bench", "--bus", endpoint, "--wait-for", "probe", *extra],
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    wall = time.perf_counter() - started
    time.sleep(0.2)
    token.undeclare()
    subscriber.undeclare()
    session.close()
    print(f"  replay {' '.join(extra)}: exit {result.returncode}; {result.stderr.strip().splitlines()[-1]}")
    print(f"  subscriber received {count[0]} messages ({len(received)} States)")
    return received, wall


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seconds", type=float, default=10.0, help="sim seconds of the recorded flight")
    args = parser.parse_args()
    log = Path(tempfile.mkdtemp()) / "flight.mcap"
    endpoint = _endpoint()
    subprocess.run(
        [*FLIGHTLOOP, "fly", "--headless", "--fast", "--rate", "1000", "--duration", str(args.seconds),
         "--record", str(log), "--bus", endpoint],
        check=True, capture_output=True, timeout=600,
    )  # fmt: skip
    print(f"recorded {args.seconds:g} s at 1000 Hz: {log} ({log.stat().st_size / 1e6:.1f} MB)")

    received, _wall = _replay(log, _endpoint(), ["--fast"])
    span = received[-1][1] - received[0][1]
    sim = (received[-1][0] - received[0][0]) * 1e-9
    print(f"fast: {len(received) / span:,.0f} States/s received, {sim / span:.0f}x real time (goal >= 100x)")

    received, _wall = _replay(log, _endpoint(), ["--speed", "1"])
    t0, w0 = received[0]
    errors = [(wall - w0) - (t - t0) * 1e-9 for t, wall in received]
    print(
        f"speed 1: timing error (received - scheduled) over {len(errors)} States: mean "
        f"{statistics.fmean(errors) * 1e3:.3f} ms, max {max(errors) * 1e3:.3f} ms, "
        f"min {min(errors) * 1e3:.3f} ms, "
        f"at the end {errors[-1] * 1e3:.3f} ms (drift)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
