"""The 3D view in Chromium against ``flightloop fly --aircraft f16 --cueing classical``: the F-16 is drawn
with its own mesh, and the motion platform appears beside it and moves with the cueing output.

The test is a pilot on the bus: a pull on the stick (a pitch-up pulse) loads the aircraft, the classical
washout moves the platform, and the view's readouts change: the legs' stroke used (from the
PlatformCommand it drew) and the lengths of the legs its scene holds (read back from the scene's line
segments). A platform driver (``flightloop platform``, simulated servos) that joins is drawn instead of
the command while it publishes. Screenshots go to tests/artifacts/, to be looked at.
"""

from __future__ import annotations

import re
import subprocess
import time

import numpy as np
import pytest
from viewer_harness import ARTIFACTS, ViewerProcess, open_viewer, scene_pixels, start_with_urls, stop_fly

from simulator import bus, messages
from simulator.messages import PilotInput
from tests.helpers import FLIGHTLOOP, REPO, free_port, wait_until

pytestmark = pytest.mark.browser
RUN = "platformview"


def strokes(page: object) -> np.ndarray:
    """The six legs' stroke used, %, as the view's motion-platform readout shows them."""
    text = page.inner_text("body")  # type: ignore[attr-defined]
    match = re.search(r"stroke used\s+((?:\d+%\s*){6})", text)
    assert match, f"no stroke readout; page text: {text[-800:]!r}"
    return np.array([float(v) for v in re.findall(r"(\d+)%", match.group(1))])


def legs_drawn_m(page: object) -> np.ndarray:
    """The lengths of the six legs as the view's scene holds them (its line segments), m."""
    text = page.inner_text("body")  # type: ignore[attr-defined]
    match = re.search(r"legs drawn\s+((?:[0-9.]+\s*){6})m", text)
    assert match, f"no legs readout; page text: {text[-800:]!r}"
    return np.array([float(v) for v in match.group(1).split()])


def green_pixels(pixels: np.ndarray) -> int:
    """Pixels of the legs' colour at low stroke (green (40, 200, 80)); the ground is paler."""
    r, g, b = pixels[..., 0], pixels[..., 1], pixels[..., 2]
    return int(((g > 150) & (r < 120) & (b < 120)).sum())


def test_the_f16_mesh_and_the_platform_moving_with_the_cueing(page: object, endpoint: str) -> None:
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    arguments = ["fly", "--bus", endpoint, "--run", RUN, "--port", str(free_port())]
    process, urls = start_with_urls([*arguments, "--aircraft", "f16", "--cueing", "classical"])
    session = bus.open_session(endpoint)
    try:
        pilot = session.declare_publisher(bus.key(RUN, "pilot"))
        open_viewer(page, ViewerProcess(process=process, url=urls["viewer"], run=RUN))
        page.get_by_text(f"live · run {RUN}").wait_for(timeout=60_000)  # type: ignore[attr-defined]
        assert wait_until(lambda: "stroke used" in page.inner_text("body"), 60)  # type: ignore[attr-defined]
        text = page.inner_text("body")  # type: ignore[attr-defined]
        assert re.search(r"aircraft\s+f16", text) and "generic light single" not in text
        assert "commanded (classical, running" in text
        # Trimmed: the platform holds the trim's pitch attitude (tilt coordination of the steady
        # g·sin(theta) along body x), a few per cent of stroke.
        assert wait_until(lambda: strokes(page).max() < 15.0, 30), strokes(page)
        time.sleep(3.0)  # software WebGL stalls the page for a few seconds after loading
        trim, trim_legs = strokes(page), legs_drawn_m(page)
        green = green_pixels(scene_pixels(page, ARTIFACTS / "platform_1_f16_trim.png"))
        assert green > 30, f"no green legs at trim ({green} px)"

        for seq in range(10):  # 1 s of aft stick: a pitch-up pulse
            pilot.put(messages.encode(PilotInput(t_ns=0, seq=seq, stick_pitch=0.25, source="test")))
            time.sleep(0.1)
        pilot.put(messages.encode(PilotInput(t_ns=0, seq=10, stick_pitch=0.0, source="test")))
        assert wait_until(lambda: np.abs(strokes(page) - trim).max() > 20.0, 20), (trim, strokes(page))
        assert np.abs(legs_drawn_m(page) - trim_legs).max() > 0.03  # the scene's legs moved with it
        scene_pixels(page, ARTIFACTS / "platform_2_f16_pulled.png")

        # A platform driver joins: the view draws what its (simulated) actuators achieve, and goes back
        # to the sim's command when the driver stops.
        driver = subprocess.Popen(
            [*FLIGHTLOOP, "platform", "--bus", endpoint, "--run", RUN, "--udp", f"127.0.0.1:{free_port()}"],
            cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )  # fmt: skip
        try:
            assert wait_until(lambda: "achieved (simulated servos" in page.inner_text("body"), 30)  # type: ignore[attr-defined]
        finally:
            driver.terminate()
            driver.wait(timeout=20)
        assert wait_until(lambda: "commanded (classical" in page.inner_text("body"), 10)  # type: ignore[attr-defined]
    finally:
        session.close()
        code = stop_fly(process)
    assert code == 0
