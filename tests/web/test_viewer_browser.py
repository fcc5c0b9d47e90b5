"""The viewer in a real browser: Debian Chromium (Playwright) on a viewer fed by a live State stream.

Screenshots go to tests/artifacts/ (gitignored), to be looked at by a person.
"""

from __future__ import annotations

import re
import time

import numpy as np
import pytest
from viewer_harness import (
    ARTIFACTS,
    StateStream,
    ViewerProcess,
    choose_camera,
    open_viewer,
    readouts,
    scene_pixels,
    wait_until_in_step,
)

from tests.helpers import wait_until

pytestmark = pytest.mark.browser

LAG_S = 1.5
"""Most the page's readout may lag the live stream, s. 1 s failed once by 10 ms (19.02 s shown at the
stream's 20.03 s) in a whole-suite run on 2 cores, the page rendered in software; a page that stopped
following lags by the test's 2.5 s wait or more."""

GIZMO_PX = 70
"""Width (px) of the left strip the viewer's axes gizmo sits in, left out of the colour counts."""


def test_viewer_follows_live_stream(
    viewer_process: ViewerProcess, state_stream: StateStream, page: object
) -> None:
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    open_viewer(page, viewer_process)
    page.get_by_text("live · run webtest").wait_for(timeout=20_000)  # type: ignore[attr-defined]
    page.get_by_text("sim time").wait_for(timeout=10_000)  # type: ignore[attr-defined]
    wait_until_in_step(page, state_stream)

    path = state_stream.path
    before = state_stream.last
    wall1 = time.monotonic()
    first = readouts(page)
    after = state_stream.last
    assert before is not None and after is not None
    t1, alt1 = first["sim time"], first["altitude"]
    assert before.t_ns / 1e9 - LAG_S < t1 <= after.t_ns / 1e9 + 0.01, f"readout lags by > {LAG_S} s"
    assert alt1 == pytest.approx(path.start_altitude_m + path.climb_mps * t1, abs=0.5)
    assert first["airspeed"] == pytest.approx(path.tas_mps, abs=0.1)
    assert first["loop rate"] == pytest.approx(100.0)
    shot1 = scene_pixels(page, ARTIFACTS / "viewer_1.png")

    time.sleep(2.5)
    before, wall2 = state_stream.last, time.monotonic()
    second = readouts(page)
    after = state_stream.last
    t2, alt2 = second["sim time"], second["altitude"]
    shot2 = scene_pixels(page, ARTIFACTS / "viewer_2.png")
    # The page keeps following the stream (which runs in real time, so its sim time went on with the
    # wall clock; a loaded machine may stretch the 2.5 s wait, so the bound is on the stream's time).
    assert before is not None and after is not None
    assert before.t_ns / 1e9 - LAG_S < t2 <= after.t_ns / 1e9 + 0.01, f"readout lags by > {LAG_S} s"
    assert t2 - t1 > 2.0 and t2 - t1 <= wall2 - wall1 + 1.0
    assert alt2 - alt1 == pytest.approx(path.climb_mps * (t2 - t1), abs=0.5)

    changed = np.any(np.abs(shot2 - shot1) > 24, axis=2).mean()
    assert changed > 0.01, f"the 3D view barely changed while the aircraft flew ({changed:.2%} of pixels)"
    # The aeroplane's colours (white fuselage aside) are on screen: blue wing and red fin, the axes'
    # gizmo in the bottom-left corner left out (87 blue and 95 red pixels of its own, which were all the
    # red an earlier count found: the shaded fin is about (238, 86, 86), the orange trail (223, 160, 73)).
    # How much wing shows depends on the bank the stream's turn has at the shot: 107-139 pixels seen, the
    # fin 140-146 (a bound of 200 blue with the gizmo in failed once, the wing nearly edge-on).
    scene = shot2[:, GIZMO_PX:]
    r, g, b = scene[..., 0], scene[..., 1], scene[..., 2]
    blue = (b > 140) & (r < 80) & (g < 120)
    red = (r > 150) & (r - g > 110) & (r - b > 110)
    assert blue.sum() > 40 and red.sum() > 40, "aeroplane not visible in the chase view"

    # Free camera: the camera stays put and the aircraft flies on across the view.
    choose_camera(page, "free")
    time.sleep(1.5)
    scene_pixels(page, ARTIFACTS / "viewer_3_free_camera.png")


def test_viewer_survives_bad_messages_and_sim_restart(
    viewer_process: ViewerProcess, state_stream: StateStream, page: object
) -> None:
    open_viewer(page, viewer_process)
    page.get_by_text("live · run webtest").wait_for(timeout=20_000)  # type: ignore[attr-defined]
    # Jump the stream to sim time 1000 s, so that a restart from 0 is unmistakable on a slow page.
    state_stream.stop()
    state_stream.start(t0_s=1000.0)
    assert wait_until(lambda: readouts(page)["sim time"] >= 1000.0, timeout_s=30)

    state_stream.stop()
    state_stream.publish_raw("state", b"{not json")
    state_stream.publish_raw("state", b'{"t_ns": -1, "seq": 0}')
    page.get_by_text(re.compile(r"bad messages: \d+")).wait_for(timeout=10_000)  # type: ignore[attr-defined]
    page.get_by_text(re.compile(r"no data for \d+ s")).wait_for(timeout=10_000)  # type: ignore[attr-defined]
    assert viewer_process.process.poll() is None, "viewer died on bad messages"

    state_stream.start()  # the sim comes back: sim time starts again from 0
    page.get_by_text("live · run webtest").wait_for(timeout=30_000)  # type: ignore[attr-defined]
    assert wait_until(lambda: readouts(page)["sim time"] < 500.0, timeout_s=30), page.inner_text("body")  # type: ignore[attr-defined]
    assert viewer_process.process.poll() is None
