"""``flightloop fly`` with its viewer, in a real browser: the page shows the real sim flying.

The test is a pilot on the bus: it rolls the aircraft with PilotInput and checks that the page's
attitude readout and the 3D view follow. Screenshots go to tests/artifacts/.
"""

from __future__ import annotations

import time

import numpy as np
import pytest
from viewer_harness import (
    ARTIFACTS,
    ViewerProcess,
    number,
    open_viewer,
    readouts,
    scene_pixels,
    start_fly,
    stop_fly,
)

from simulator import bus, messages
from simulator.messages import PilotInput

pytestmark = pytest.mark.browser
RUN = "e2e"


def test_the_browser_shows_the_sim_flying_and_following_the_pilot(page: object, endpoint: str) -> None:
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    process, urls = start_fly(endpoint, RUN)
    pilot_session = bus.open_session(endpoint)
    try:
        open_viewer(page, ViewerProcess(process=process, url=urls["viewer"], run=RUN))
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
        code = stop_fly(process)
    assert code == 0
