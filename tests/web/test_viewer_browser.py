"""The viewer in a real browser: Debian Chromium (Playwright) on a viewer fed by a live State stream.

Screenshots go to tests/artifacts/ (gitignored), to be looked at by a person.
"""

from __future__ import annotations

import io
import os
import re
import shutil
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from viewer_harness import ARTIFACTS, StateStream, ViewerProcess

pytestmark = pytest.mark.browser

CHROMIUM = Path("/usr/bin/chromium")
CHROMIUM_ARGS = [
    "--headless=new",
    "--no-sandbox",
    "--disable-gpu",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]
VIEWPORT = {"width": 1280, "height": 800}
SCENE_CLIP = {"x": 0, "y": 0, "width": 900, "height": 800}
"""The part of the page that is only the 3D canvas (the GUI panel sits on the right)."""
HIDE_NOTIFICATIONS = ".mantine-Notifications-root { display: none !important; }"


@pytest.fixture
def page() -> Iterator[object]:
    """A Chromium page (headless, software WebGL); skipped without chromium unless CI is set."""
    if not CHROMIUM.exists() and shutil.which("chromium") is None:
        if os.environ.get("CI"):
            pytest.fail("chromium is not installed (/usr/bin/chromium) and CI is set")
        pytest.skip("chromium is not installed (/usr/bin/chromium): apt-get install chromium")
    sync_api = pytest.importorskip("playwright.sync_api")
    with sync_api.sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)
        try:
            yield browser.new_page(viewport=VIEWPORT)
        finally:
            browser.close()


def _readouts(page: object) -> dict[str, float]:
    """Sim time (s), altitude (m), airspeed (m/s) and loop rate (Hz), read at one moment."""
    text = page.inner_text("body")  # type: ignore[attr-defined]
    units = {"sim time": "s", "altitude": "m", "airspeed": "m/s", "loop rate": "Hz"}
    return {name: _number(text, name, unit) for name, unit in units.items()}


def _number(text: str, name: str, unit: str) -> float:
    """The number after a readout's name in the page text, e.g. ``sim time  12.34 s``."""
    match = re.search(rf"{re.escape(name)}\s+(-?[0-9.]+)\s*{re.escape(unit)}", text)
    assert match, f"no {name!r} readout on the page; page text: {text[:600]!r}"
    return float(match.group(1))


def _scene_pixels(page: object, path: Path) -> np.ndarray:
    png = page.screenshot(clip=SCENE_CLIP)  # type: ignore[attr-defined]
    path.write_bytes(png)
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=np.int16)


def _wait_until_in_step(page: object, stream: StateStream, timeout_s: float = 20.0) -> float:
    """Wait until the page's sim time is within 0.5 s of the stream; return how long that took.

    Right after loading, software WebGL (SwiftShader) blocks the page for a few seconds while it
    compiles shaders; the page then catches up on the queued updates.
    """
    start = time.monotonic()
    while True:
        published = stream.last
        shown = _readouts(page)["sim time"]
        if published is not None and abs(published.t_ns / 1e9 - shown) < 0.5:
            return time.monotonic() - start
        if time.monotonic() - start > timeout_s:
            pytest.fail(f"page sim time {shown} s never caught up with the stream ({published})")
        time.sleep(0.2)


def _open(page: object, viewer: ViewerProcess) -> None:
    page.goto(viewer.url)  # type: ignore[attr-defined]
    page.add_style_tag(content=HIDE_NOTIFICATIONS)  # type: ignore[attr-defined]


def test_viewer_follows_live_stream(
    viewer_process: ViewerProcess, state_stream: StateStream, page: object
) -> None:
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    _open(page, viewer_process)
    page.get_by_text("live · run webtest").wait_for(timeout=20_000)  # type: ignore[attr-defined]
    page.get_by_text("sim time").wait_for(timeout=10_000)  # type: ignore[attr-defined]
    _wait_until_in_step(page, state_stream)

    path = state_stream.path
    before = state_stream.last
    wall1 = time.monotonic()
    first = _readouts(page)
    after = state_stream.last
    assert before is not None and after is not None
    t1, alt1 = first["sim time"], first["altitude"]
    assert before.t_ns / 1e9 - 1.0 < t1 <= after.t_ns / 1e9 + 0.01, "readout lags the stream by > 1 s"
    assert alt1 == pytest.approx(path.start_altitude_m + path.climb_mps * t1, abs=0.5)
    assert first["airspeed"] == pytest.approx(path.tas_mps, abs=0.1)
    assert first["loop rate"] == pytest.approx(100.0)
    shot1 = _scene_pixels(page, ARTIFACTS / "viewer_1.png")

    time.sleep(2.5)
    wall2 = time.monotonic()
    second = _readouts(page)
    t2, alt2 = second["sim time"], second["altitude"]
    shot2 = _scene_pixels(page, ARTIFACTS / "viewer_2.png")
    # The stream runs in real time, so sim time on the page advances with the wall clock.
    assert t2 - t1 == pytest.approx(wall2 - wall1, abs=1.0)
    assert alt2 - alt1 == pytest.approx(path.climb_mps * (t2 - t1), abs=0.5)

    changed = np.any(np.abs(shot2 - shot1) > 24, axis=2).mean()
    assert changed > 0.01, f"the 3D view barely changed while the aircraft flew ({changed:.2%} of pixels)"
    # The aeroplane's colours (white fuselage aside) are on screen: blue wing and red fin.
    blue = (shot2[..., 2] > 140) & (shot2[..., 0] < 80) & (shot2[..., 1] < 120)
    red = (shot2[..., 0] > 150) & (shot2[..., 1] < 80) & (shot2[..., 2] < 80)
    assert blue.sum() > 200 and red.sum() > 20, "aeroplane not visible in the chase view"

    # Chase camera off: the camera stays put and the aircraft flies on across the view.
    page.get_by_text("chase camera").click()  # type: ignore[attr-defined]
    time.sleep(1.5)
    _scene_pixels(page, ARTIFACTS / "viewer_3_free_camera.png")


def test_viewer_survives_bad_messages_and_sim_restart(
    viewer_process: ViewerProcess, state_stream: StateStream, page: object
) -> None:
    _open(page, viewer_process)
    page.get_by_text("live · run webtest").wait_for(timeout=20_000)  # type: ignore[attr-defined]

    state_stream.stop()
    state_stream.publish_raw("state", b"{not json")
    state_stream.publish_raw("state", b'{"t_ns": -1, "seq": 0}')
    page.get_by_text(re.compile(r"bad messages: \d+")).wait_for(timeout=10_000)  # type: ignore[attr-defined]
    page.get_by_text(re.compile(r"no data for \d+ s")).wait_for(timeout=10_000)  # type: ignore[attr-defined]
    assert viewer_process.process.poll() is None, "viewer died on bad messages"

    state_stream.start()  # the sim comes back: sim time starts again from 0
    page.get_by_text("live · run webtest").wait_for(timeout=20_000)  # type: ignore[attr-defined]
    time.sleep(0.5)
    assert _readouts(page)["sim time"] < 5.0
    assert viewer_process.process.poll() is None
