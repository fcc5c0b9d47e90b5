"""Benchmark: the cockpit page's input-to-sim latency and update rates, in headless Chromium.

Run: ``.venv/bin/python bench/bench_cockpit.py [--presses 20] [--view on|off]`` (needs Debian chromium).
It starts ``flightloop fly`` (sim at 500 Hz + viewer + cockpit), opens the cockpit page, and presses
the pull key ``--presses`` times. Latency is from the key press (Playwright's ``keyboard.down``) to the
first State on the bus whose elevator has moved: it includes the page's 50 Hz send period, the
WebSocket, the cockpit server, Zenoh, one sim tick and the State's way back over Zenoh. Also printed:
the page's own input and display rates as it reports them. With ``--view on`` the 3D view renders
in the same page; this machine has no GPU, so Chromium renders it in software.
"""

from __future__ import annotations

import argparse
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

from simulator import bus, messages
from simulator.messages import State

CHROMIUM_ARGS = [
    "--headless=new",
    "--no-sandbox",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


class ElevatorWatch:
    """Notes the wall time of every State whose elevator differs from the previous one."""

    def __init__(self, session, run: str) -> None:
        self.changed = threading.Event()
        self.changed_at = 0.0
        self._last: float | None = None
        self._subscriber = session.declare_subscriber(bus.key(run, "state"), self._on_state)

    def _on_state(self, sample) -> None:
        elevator = messages.decode(sample.payload.to_bytes(), State).controls.elevator_rad
        if self._last is not None and elevator != self._last and not self.changed.is_set():
            self.changed_at = time.perf_counter()
            self.changed.set()
        self._last = elevator


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--presses", type=int, default=20)
    parser.add_argument("--view", choices=["on", "off"], default="off")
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
    latencies = []
    try:
        with sync_playwright() as playwright:
            browser = playwright.chromium.launch(executable_path=chromium, args=CHROMIUM_ARGS)
            page = browser.new_page(viewport={"width": 1280, "height": 800})
            page.goto(f"{url}?view={args.view}")
            page.get_by_text(f"live · run {run}").wait_for(timeout=30_000)
            time.sleep(3.0)
            for key_action in ["down", "up"] * args.presses:
                time.sleep(1.0)  # the key axis reaches full travel in 0.67 s, centre in 0.33 s
                watch.changed.clear()
                pressed = time.perf_counter()
                getattr(page.keyboard, key_action)("ArrowDown")
                if watch.changed.wait(5.0):
                    latencies.append((watch.changed_at - pressed) * 1e3)
            rates = {name: page.inner_text(f"#{name}") for name in ("input_rate_hz", "page_hz")}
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
    numbers = {name: re.search(r"\d+", text).group() for name, text in rates.items()}
    print(f"page input rate {numbers['input_rate_hz']} Hz (sent), display {numbers['page_hz']} Hz")


if __name__ == "__main__":
    main()
