"""``flightloop fly`` with its viewer, in a real browser: the page shows the real sim flying.

The test is a pilot on the bus: it rolls the aircraft with PilotInput and checks that the page's
attitude readout and the 3D view follow. Screenshots go to tests/artifacts/.
"""

from __future__ import annotations

import queue
import signal
import subprocess
import threading
import time

import numpy as np
import pytest
from viewer_harness import ARTIFACTS, ViewerProcess, number, open_viewer, readouts, scene_pixels

from simulator import bus, messages
from simulator.messages import PilotInput
from tests.helpers import FLIGHTLOOP, REPO, free_port

pytestmark = pytest.mark.browser
RUN = "e2e"


def start_fly(endpoint: str) -> tuple[subprocess.Popen[str], str]:
    """Start ``flightloop fly`` (sim + viewer, real time); return it and the viewer's URL."""
    process = subprocess.Popen(
        [*FLIGHTLOOP, "fly", "--bus", endpoint, "--run", RUN, "--port", str(free_port())],
        cwd=REPO,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    lines: queue.SimpleQueue[str] = queue.SimpleQueue()
    threading.Thread(target=lambda: [lines.put(line) for line in process.stdout], daemon=True).start()
    deadline = time.monotonic() + 30
    seen = []
    while time.monotonic() < deadline and process.poll() is None:
        try:
            line = lines.get(timeout=0.5)
        except queue.Empty:
            continue
        seen.append(line)
        if line.startswith("viewer: http://"):
            return process, line.split(" ", 1)[1].strip()
    process.kill()
    pytest.fail(f"fly did not start its viewer; output: {''.join(seen)!r}")


def test_the_browser_shows_the_sim_flying_and_following_the_pilot(page: object, endpoint: str) -> None:
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    process, url = start_fly(endpoint)
    pilot_session = bus.open_session(endpoint)
    try:
        open_viewer(page, ViewerProcess(process=process, url=url, run=RUN))
        page.get_by_text(f"live · run {RUN}").wait_for(timeout=30_000)  # type: ignore[attr-defined]
        time.sleep(5.0)  # software WebGL stalls the page for a few seconds after loading
        first = readouts(page)
        assert first["altitude"] == pytest.approx(1000.0, abs=2.0)  # the Navion's trim condition
        assert first["airspeed"] == pytest.approx(53.6, abs=0.2)
        assert first["loop rate"] == pytest.approx(500.0)
        level = scene_pixels(page, ARTIFACTS / "fly_1_level.png")

        pilot = pilot_session.declare_publisher(bus.key(RUN, "pilot"))
        for seq in range(30):  # 3 s of right stick, as a pilot would hold it
            pilot.put(messages.encode(PilotInput(t_ns=0, seq=seq, stick_roll=0.3, source="test")))
            time.sleep(0.1)
        text = page.inner_text("body")  # type: ignore[attr-defined]
        second = readouts(page)
        banked = scene_pixels(page, ARTIFACTS / "fly_2_rolled_right.png")
        assert second["sim time"] > first["sim time"] + 2.0
        assert number(text, "roll", "°") > 20.0  # rolled right, as the stick asked
        changed = np.any(np.abs(banked - level) > 24, axis=2).mean()
        assert changed > 0.01, f"the 3D view barely changed as the aircraft rolled ({changed:.2%} of pixels)"
    finally:
        pilot_session.close()
        process.send_signal(signal.SIGTERM)
        try:
            process.wait(timeout=30)
        finally:
            if process.poll() is None:
                process.kill()
    assert process.returncode == 0
