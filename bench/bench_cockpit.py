"""Benchmark: the cockpit page's input-to-sim latency and update rates, in headless Chromium.

Run: ``.venv/bin/python bench/bench_cockpit.py [--presses 20] [--view on|off] [--window 10]`` (needs
Debian chromium). It starts ``flightloop fly`` (sim at 500 Hz + viewer + cockpit), opens the cockpit
page, and presses the pull key ``--presses`` times. Latency is from the key press (Playwright's
``keyboard.down``) to the first State on the bus whose elevator has moved: it includes the page's
50 Hz send period, the WebSocket, the cockpit server (which maps the raw axes: dead zone, expo,
trim), Zenoh, one sim tick and the State's way back over Zenoh. It is split into stages (``STAGES``):
the page handling the key event, the page sending a frame whose mapped stick moved (the key's ramp
through the dead zone and the 50 Hz period), the cockpit server and Zenoh, the sim; and the cockpit
server alone is probed with raw frames sent from here over its WebSocket. Also printed: the page's own
input and display rates as it reports them. With ``--view on`` the 3D view renders in the same page; this
machine has no GPU, so Chromium renders it in software.

Then, over ``--window`` s each, with the page still open: the viewer process's CPU (from
``/proc/<pid>/stat``, user + system, % of one core) and the sim's loop figures from its LoopStats, first
as is and then with two stalled clients added (a cockpit WebSocket and a viser WebSocket that connect
and never read): the sim's realtime factor and overruns, the viewer's CPU and resident memory, and
whether the open page still updates, side by side.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import signal
import socket
import statistics
import subprocess
import sys
import threading
import time

from playwright.sync_api import sync_playwright
from websockets.sync.client import connect

from simulator import bus, messages
from simulator.messages import State

# No --use-angle=swiftshader: it composites every frame through SwiftShader's GL and holds the page's
# requestAnimationFrame to 11-36 Hz on 2 cores (60 Hz without it, measured on a bare canvas and on the
# cockpit page); WebGL still runs on SwiftShader (Vulkan) for the 3D view.
CHROMIUM_ARGS = [
    "--headless=new",
    "--no-sandbox",
    "--enable-unsafe-swiftshader",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


STAGES = (
    "key press -> page has handled it",
    "handled -> page sends the moved stick",
    "page send -> PilotInput on the bus",
    "PilotInput on the bus -> State with it",
)
"""The latency's stages: Playwright's key press returns once the page's main thread handled the event;
the page stamps its send time (its clock, epoch) into the frame, which the PilotInput carries; the
other marks are the wall time here. Page and bench share the machine's clock."""


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


class ElevatorWatch:
    """Notes the wall time (epoch s) of the first State whose elevator differs from the previous one,
    and of the first PilotInput whose pitch stick did, with the page's send time that it carries."""

    def __init__(self, session, run: str) -> None:
        self.changed = threading.Event()
        self.changed_at = 0.0
        self.pilot_sent_at = self.pilot_arrived_at = float("nan")
        self._last: float | None = None
        self._last_stick: float | None = None
        self._subscribers = [
            session.declare_subscriber(bus.key(run, "state"), self._on_state),
            session.declare_subscriber(bus.key(run, "pilot"), self._on_pilot),
        ]

    def clear(self) -> None:
        self.changed.clear()
        self.pilot_sent_at = self.pilot_arrived_at = float("nan")

    def _on_state(self, sample) -> None:
        elevator = messages.decode(sample.payload.to_bytes(), State).controls.elevator_rad
        if self._last is not None and elevator != self._last and not self.changed.is_set():
            self.changed_at = time.time()
            self.changed.set()
        self._last = elevator

    def _on_pilot(self, sample) -> None:
        pilot = messages.decode(sample.payload.to_bytes(), messages.PilotInput)
        moved = self._last_stick is not None and pilot.stick_pitch != self._last_stick
        if moved and self.pilot_sent_at != self.pilot_sent_at:  # the first since clear()
            self.pilot_sent_at, self.pilot_arrived_at = pilot.t_ns / 1e9, time.time()
        self._last_stick = pilot.stick_pitch


class ServerProbe:
    """The cockpit server alone: raw frames sent from here over its WebSocket, stamped with this clock,
    and the wall time each comes back as a PilotInput on the bus (WebSocket, mapping, Zenoh)."""

    SOURCE = "bench-probe"

    def __init__(self, session, run: str) -> None:
        self.arrived: dict[int, float] = {}
        self._subscriber = session.declare_subscriber(bus.key(run, "pilot"), self._on_pilot)

    def _on_pilot(self, sample) -> None:
        pilot = messages.decode(sample.payload.to_bytes(), messages.PilotInput)
        if pilot.source == self.SOURCE:
            self.arrived[pilot.t_ns] = time.time()

    def run(self, cockpit_port: int, frames: int, period_s: float = 0.1) -> list[float]:
        """Send ``frames`` raw frames, one per ``period_s``; their latencies, ms (lost ones left out)."""
        sent = []
        with connect(f"ws://127.0.0.1:{cockpit_port}/ws") as socket_:
            for seq in range(frames):
                t_ns = time.time_ns()
                raw = {"t_ns": t_ns, "seq": seq, "pitch": 0.5 * (-1) ** seq, "source": self.SOURCE}
                socket_.send(json.dumps({"raw": raw}))
                sent.append(t_ns)
                time.sleep(period_s)
            time.sleep(1.0)
        return [(self.arrived[t] - t / 1e9) * 1e3 for t in sent if t in self.arrived]


class LoopWatch:
    """Every LoopStats of the run, with the wall time it arrived."""

    def __init__(self, session, run: str) -> None:
        self.stats: list[tuple[float, messages.LoopStats]] = []
        self._subscriber = session.declare_subscriber(bus.key(run, "loop"), self._on_stats)

    def _on_stats(self, sample) -> None:
        self.stats.append((time.monotonic(), messages.decode(sample.payload.to_bytes(), messages.LoopStats)))

    def since(self, start: float) -> list[messages.LoopStats]:
        return [s for t, s in self.stats if t >= start]


def cpu_s(pid: int) -> float:
    """User + system CPU time of a process so far, s."""
    fields = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def rss_mb(pid: int) -> float:
    for line in open(f"/proc/{pid}/status"):
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return float("nan")


def viewer_pid(parent: int) -> int:
    """The viewer child of the fly process (``... simulator.cli view ...``)."""
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                stat = open(f"/proc/{entry}/stat").read().rsplit(")", 1)[1].split()
                cmdline = open(f"/proc/{entry}/cmdline").read().split("\0")
            except OSError:
                continue
            if int(stat[1]) == parent and "view" in cmdline:
                return int(entry)
    raise RuntimeError("no viewer process under the fly process")


def stalled_socket(host: str, port: int) -> socket.socket:
    """A TCP connection with a tiny receive buffer, for a client that never reads."""
    sock = socket.socket()
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
    sock.connect((host, port))
    return sock


def measure(page, pid: int, loops: LoopWatch, window_s: float) -> dict[str, float]:
    """Viewer CPU and memory, sim loop figures and page updates over ``window_s``."""
    start, cpu0 = time.monotonic(), cpu_s(pid)
    t0 = float(page.inner_text("#sim_time").split()[0])
    time.sleep(window_s)
    wall = time.monotonic() - start
    cpu = (cpu_s(pid) - cpu0) / wall * 100
    stats = loops.since(start)
    t1 = float(page.inner_text("#sim_time").split()[0])
    return {
        "viewer CPU %": cpu,
        "viewer RSS MB": rss_mb(pid),
        "sim realtime factor": statistics.mean(s.realtime_factor for s in stats),
        "sim overruns": float(sum(s.overruns for s in stats)),
        "sim lateness max us": max(s.lateness_max_us for s in stats),
        "page sim-time advance s": t1 - t0,
        "page display Hz": float(re.search(r"\d+", page.inner_text("#page_hz")).group()),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--presses", type=int, default=20)
    parser.add_argument("--view", choices=["on", "off"], default="off")
    parser.add_argument("--window", type=float, default=10.0, help="seconds per CPU / stall window")
    args = parser.parse_args()
    chromium = shutil.which("chromium")
    if chromium is None:
        sys.exit("bench_cockpit: needs Debian chromium (apt-get install chromium)")
    endpoint, run, port = f"tcp/127.0.0.1:{free_port()}", "bench", free_port()
    fly = subprocess.Popen([sys.executable, "-m", "simulator.cli", "fly", "--bus", endpoint, "--run", run,
                            "--port", str(port)], stdout=subprocess.PIPE, text=True)  # fmt: skip
    for line in fly.stdout:
        if line.startswith("cockpit: "):
            url = line.split(" ", 1)[1].strip()
            break
    session = bus.open_session(endpoint)
    watch = ElevatorWatch(session, run)
    loops = LoopWatch(session, run)
    probe = ServerProbe(session, run)
    viewer = viewer_pid(fly.pid)
    latencies = []
    stages: dict[str, list[float]] = {name: [] for name in STAGES}
    try:
        with sync_playwright() as playwright:
            browser = playwright.chromium.launch(executable_path=chromium, args=CHROMIUM_ARGS)
            page = browser.new_page(viewport={"width": 1280, "height": 800})
            page.goto(f"{url}?view={args.view}")
            page.get_by_text(f"live · run {run}").wait_for(timeout=30_000)
            time.sleep(3.0)
            for key_action in ["down", "up"] * args.presses:
                time.sleep(1.0)  # the key axis reaches full travel in 0.67 s, centre in 0.33 s
                watch.clear()
                pressed = time.time()
                getattr(page.keyboard, key_action)("ArrowDown")
                dispatched = time.time()
                if watch.changed.wait(5.0):
                    latencies.append((watch.changed_at - pressed) * 1e3)
                    marks = (pressed, dispatched, watch.pilot_sent_at, watch.pilot_arrived_at)
                    for name, start, end in zip(STAGES, marks, (*marks[1:], watch.changed_at), strict=True):
                        stages[name].append((end - start) * 1e3)
            rates = {name: page.inner_text(f"#{name}") for name in ("input_rate_hz", "page_hz")}
            page.keyboard.up("ArrowDown")
            cockpit_port = int(url.rsplit(":", 1)[1].strip("/"))
            server_only = sorted(probe.run(cockpit_port, args.presses * 2))
            normal = measure(page, viewer, loops, args.window)
            stalled = [
                connect(f"ws://127.0.0.1:{cockpit_port}/ws", sock=stalled_socket("127.0.0.1", cockpit_port)),
                connect(f"ws://127.0.0.1:{port}", sock=stalled_socket("127.0.0.1", port),
                        subprotocols=["viser-v" + viser_version()]),
            ]  # fmt: skip
            with_stalled = measure(page, viewer, loops, args.window)
            for client in stalled:
                client.socket.close()
            browser.close()
    finally:
        session.close()
        fly.send_signal(signal.SIGTERM)
        fly.wait(30)
    latencies.sort()
    p95 = latencies[int(0.95 * (len(latencies) - 1))]
    print(f"input-to-sim latency, view {args.view}, {len(latencies)} key events: "
          f"median {statistics.median(latencies):.1f} ms, p95 {p95:.1f} ms, "
          f"max {latencies[-1]:.1f} ms")  # fmt: skip
    for name, values in stages.items():
        values = sorted(v for v in values if v == v)
        if values:
            p95 = values[int(0.95 * (len(values) - 1))]
            print(f"  {name:40s} median {statistics.median(values):7.1f} ms, "
                  f"p95 {p95:7.1f} ms, max {values[-1]:7.1f} ms")  # fmt: skip
    if server_only:
        p95 = server_only[int(0.95 * (len(server_only) - 1))]
        name = "cockpit server alone (bench WebSocket)"
        print(f"  {name:40s} median {statistics.median(server_only):7.1f} ms, "
              f"p95 {p95:7.1f} ms, max {server_only[-1]:7.1f} ms  ({len(server_only)} frames)")  # fmt: skip
    numbers = {name: re.search(r"\d+", text).group() for name, text in rates.items()}
    print(f"page input rate {numbers['input_rate_hz']} Hz (sent), display {numbers['page_hz']} Hz")
    print(f"{'over ' + format(args.window, 'g') + ' s, sim at 500 Hz, one page open':44s} {'as is':>10s} "
          f"{'+2 stalled':>12s} {'ratio':>7s}")  # fmt: skip
    for name, value in normal.items():
        other = with_stalled[name]
        ratio = other / value if value else float("nan")
        print(f"{name:44s} {value:10.3f} {other:12.3f} {ratio:7.2f}")


def viser_version() -> str:
    import viser

    return viser.__version__


if __name__ == "__main__":
    main()
