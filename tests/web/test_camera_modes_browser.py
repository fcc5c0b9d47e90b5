"""Camera modes of the 3D view in Chromium, two browsers at once, each with its own camera.

The State stream flies a steady right-hand circle banked 50.7°, climbing at 2.9° (60 m/s on 300 m,
3 m/s up). Both cameras keep the world's up, so the horizon is level in both (within 3°: the drawn
horizon is the edge of a 96-sided ground disc, found to a pixel or two). Where it is says which camera
it is: a rectilinear camera of vertical field of view 75° on H px (f = H/2 / tan 37.5°) draws a line
at elevation e, seen from a camera pitched up by p, at H/2 + f·tan(p − e) px from the top. So on the
480 px high pages here (f = 313 px) the cockpit camera (pitched with the nose, +2.9°) puts the horizon ~20
px below the centre, and the chase camera (looking down 11.6° at the aircraft) ~68 px above it; the
disc edge is 0.7° below the true horizon at this height. Tolerance 10 px (1.8°) for the disc's
polygon edge and the browser camera's smoothing. Small pages, because software WebGL renders every
pixel on the CPU. Screenshots go to tests/artifacts/.
"""

from __future__ import annotations

import io
import math
import time

import numpy as np
import pytest
from PIL import Image
from viewer_harness import (
    ARTIFACTS,
    StateStream,
    ViewerProcess,
    choose_camera,
    horizon_line,
    open_viewer,
    wait_until_in_step,
)

from web import backdrop

pytestmark = pytest.mark.browser
PAGE = {"width": 800, "height": 480}
PANEL_PX = 330
"""Width of viser's GUI panel on the right of the page, left out of the horizon fit."""
FOCAL_PX = PAGE["height"] / 2 / math.tan(math.radians(75.0 / 2))


def _row(camera_pitch_rad: float, dip_rad: float) -> float:
    """Row of the drawn horizon (``dip_rad`` below the true one) seen by a camera pitched up so much."""
    return PAGE["height"] / 2 + FOCAL_PX * math.tan(camera_pitch_rad + dip_rad)


def _pixels(page: object, name: str) -> np.ndarray:
    png = page.screenshot()  # type: ignore[attr-defined]
    (ARTIFACTS / name).write_bytes(png)
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=np.int16)[
        :, : PAGE["width"] - PANEL_PX
    ]


def test_two_browsers_each_with_its_own_camera_mode(
    viewer_process: ViewerProcess, state_stream: StateStream, page: object
) -> None:
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    path = state_stream.path
    climb_rad = math.asin(path.climb_mps / path.tas_mps)
    page.set_viewport_size(PAGE)  # type: ignore[attr-defined]
    second = page.context.browser.new_page(viewport=PAGE)  # type: ignore[attr-defined]
    for p in (page, second):
        open_viewer(p, viewer_process)
        p.get_by_text("live · run webtest").wait_for(timeout=60_000)
    wait_until_in_step(page, state_stream)
    wait_until_in_step(second, state_stream)

    choose_camera(page, "cockpit")
    time.sleep(2.0)
    page.get_by_text("viewer", exact=True).click()  # type: ignore[attr-defined]  # open the folder
    page.get_by_text("chase cockpit").wait_for(timeout=5_000)  # type: ignore[attr-defined]  # "cameras" row
    altitude_m = state_stream.last.h_msl_m  # type: ignore[union-attr]
    dip_rad = math.atan(altitude_m / backdrop.RADIUS_M)
    cockpit_tilt, cockpit_row = horizon_line(_pixels(page, "camera_cockpit.png"), PAGE["width"] / 2)
    chase_tilt, chase_row = horizon_line(_pixels(second, "camera_chase.png"), PAGE["width"] / 2)
    assert cockpit_tilt == pytest.approx(0.0, abs=3.0) and chase_tilt == pytest.approx(0.0, abs=3.0)
    assert cockpit_row == pytest.approx(_row(climb_rad, dip_rad), abs=10.0)
    chase_pitch_rad = -math.atan2(7.0, 28.0 + 6.0)  # scene.chase_camera's defaults: looking down
    assert chase_row == pytest.approx(_row(chase_pitch_rad, dip_rad), abs=10.0)  # the other browser's own

    choose_camera(second, "orbit")
    time.sleep(1.0)
    _pixels(second, "camera_orbit.png")
    choose_camera(page, "free")
    time.sleep(1.0)
    _pixels(page, "camera_free.png")
    page.get_by_text("free orbit").wait_for(timeout=5_000)  # type: ignore[attr-defined]
    second.close()
