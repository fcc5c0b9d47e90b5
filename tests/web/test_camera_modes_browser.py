"""Camera modes of the 3D view in Chromium: the cockpit camera banks and pitches with the aircraft,
and two browsers at once each keep their own camera.

Geometry of the checks: a rectilinear camera of vertical field of view 75° on H px (f = H/2 / tan 37.5°)
draws a line at elevation e, seen from a camera pitched up by p and not banked, at H/2 + f·tan(p − e)
px from the top; banked by φ, the same line turns by φ about the picture's centre, so it crosses the
centre column at H/2 + f·tan(p − e)/cos φ. On the 480 px high pages here f = 313 px. The drawn horizon
is the edge of a 96-sided ground disc 40 km away (0.4° below the true horizon at 300 m), found by
colour (``horizon_line``) within a pixel of where it is drawn.

* Cockpit camera fed a steady attitude (straight flight at 60 m/s): level → the horizon is level; 30°
  right bank → it tilts 30° counter-clockwise (the right wing is down, so the world turns the other
  way), 20° left → 20° clockwise, within 2°: the disc's polygon edge and the line fit over ~400
  columns give a few tenths of a degree, the rest is margin for the browser's smoothing; the banked
  line still passes where the level one did, turned about the centre (within 6 px); 10° nose up moves
  the horizon down by f·(tan(10.4°) − tan(0.4°)) = 55 px (within 6 px, ~1°).
* Two browsers, a steady right-hand circle banked 50.7° climbing at 2.9° (60 m/s on 300 m, 3 m/s up):
  the cockpit view is banked 50.7° and the chase view level (both within 3°); the cockpit camera,
  pitched up 2.9° with the climb and banked, puts the horizon ~31 px below the centre at the centre
  column, the chase camera (looking down 11.6° at the aircraft) ~62 px above it (within 6 px, ~1°);
  a free camera chosen after the cockpit one is upright again.

Small pages, because software WebGL renders every pixel on the CPU; each check takes pictures until the
horizon has the tilt it expects, for up to 20 s, and asserts on the last. Screenshots go to
tests/artifacts/.
"""

from __future__ import annotations

import io
import math
import time
from dataclasses import dataclass

import numpy as np
import pytest
from msgspec.structs import replace
from PIL import Image
from viewer_harness import (
    ARTIFACTS,
    Circle,
    StateStream,
    ViewerProcess,
    choose_camera,
    horizon_line,
    number,
    open_viewer,
    wait_until_in_step,
)

from simulator.messages import State
from web import backdrop
from web.scene import quaternion_from_euler

pytestmark = pytest.mark.browser
PAGE = {"width": 800, "height": 480}
PANEL_PX = 330
"""Width of viser's GUI panel on the right of the page, left out of the horizon fit."""
FOCAL_PX = PAGE["height"] / 2 / math.tan(math.radians(75.0 / 2))


def _row(camera_pitch_rad: float, dip_rad: float, bank_rad: float = 0.0) -> float:
    """Row where the drawn horizon (``dip_rad`` below the true one) crosses the centre column, seen by
    a camera pitched up and then banked so much."""
    return PAGE["height"] / 2 + FOCAL_PX * math.tan(camera_pitch_rad + dip_rad) / math.cos(bank_rad)


@dataclass(frozen=True)
class Straight:
    """Straight flight north at 60 m/s and 300 m, held at a bank and a pitch (rad)."""

    roll_rad: float = 0.0
    pitch_rad: float = 0.0
    tas_mps: float = 60.0
    altitude_m: float = 300.0

    def state(self, t_s: float, seq: int) -> State:
        """The State at sim time ``t_s`` (the other fields as the circle's)."""
        q = quaternion_from_euler(self.roll_rad, self.pitch_rad, 0.0)
        return replace(
            Circle().state(t_s, seq),
            position_ned_m=(self.tas_mps * t_s, 0.0, -self.altitude_m),
            h_msl_m=self.altitude_m,
            v_ned_mps=(self.tas_mps, 0.0, 0.0),
            q_body_to_ned=tuple(float(c) for c in q),
            euler_rad=(self.roll_rad, self.pitch_rad, 0.0),
            omega_body_radps=(0.0, 0.0, 0.0),
        )


def _pixels(page: object, name: str) -> np.ndarray:
    png = page.screenshot()  # type: ignore[attr-defined]
    (ARTIFACTS / name).write_bytes(png)
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=np.int16)[
        :, : PAGE["width"] - PANEL_PX
    ]


def _horizon_when_tilted(
    page: object, name: str, tilt_deg: float, tolerance_deg: float
) -> tuple[float, float]:
    """The horizon's tilt (deg) and row (px) in the page's picture, once it is tilted ``tilt_deg`` within
    ``tolerance_deg``, or the last one seen after 20 s (the caller's assertion then fails with it).

    Software WebGL on two loaded cores may take seconds to draw the frames a camera change needs: after a
    fixed 2 s wait the cockpit picture was still level once on CI and once in a dozen runs here.
    """
    deadline = time.monotonic() + 20.0
    while True:
        tilt, row = horizon_line(_pixels(page, name), PAGE["width"] / 2)
        if abs(tilt - tilt_deg) <= tolerance_deg or time.monotonic() > deadline:
            return tilt, row
        time.sleep(0.5)


def _cockpit_horizon(page: object, stream: StateStream, path: Straight, name: str) -> tuple[float, float]:
    """Fly ``path``, wait until the page shows its attitude and its picture the bank, then the horizon's
    tilt (deg) and row (px)."""
    stream.path = path  # type: ignore[assignment]
    roll_deg, pitch_deg = math.degrees(path.roll_rad), math.degrees(path.pitch_rad)
    deadline = time.monotonic() + 20.0
    while True:
        text = page.inner_text("body")  # type: ignore[attr-defined]
        shown = (number(text, "roll", "°"), number(text, "pitch", "°"))
        if shown == pytest.approx((roll_deg, pitch_deg), abs=0.11):
            break
        assert time.monotonic() < deadline, f"the page shows roll, pitch {shown}, not {roll_deg, pitch_deg}"
        time.sleep(0.2)
    time.sleep(1.0)  # the camera went out with that pose; give the browser a few frames
    return _horizon_when_tilted(page, name, roll_deg, 1.0)


def test_the_cockpit_view_banks_and_pitches_with_the_aircraft(
    viewer_process: ViewerProcess, state_stream: StateStream, page: object
) -> None:
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    page.set_viewport_size(PAGE)  # type: ignore[attr-defined]
    open_viewer(page, viewer_process)
    page.get_by_text("live · run webtest").wait_for(timeout=60_000)  # type: ignore[attr-defined]
    wait_until_in_step(page, state_stream)
    choose_camera(page, "cockpit")

    level_tilt, level_row = _cockpit_horizon(page, state_stream, Straight(), "camera_cockpit_level.png")
    assert level_tilt == pytest.approx(0.0, abs=2.0)
    dip_rad = math.atan(Straight().altitude_m / backdrop.RADIUS_M)
    assert level_row == pytest.approx(_row(0.0, dip_rad), abs=4.0)
    centre = PAGE["height"] / 2
    for roll_deg, name in (
        (30.0, "camera_cockpit_bank_right_30.png"),
        (-20.0, "camera_cockpit_bank_left_20.png"),
    ):
        roll_rad = math.radians(roll_deg)
        tilt, row = _cockpit_horizon(page, state_stream, Straight(roll_rad=roll_rad), name)
        assert tilt == pytest.approx(roll_deg, abs=2.0)  # counter-clockwise in a right bank
        assert row == pytest.approx(centre + (level_row - centre) / math.cos(roll_rad), abs=6.0)
    pitch_rad = math.radians(10.0)
    tilt, row = _cockpit_horizon(
        page, state_stream, Straight(pitch_rad=pitch_rad), "camera_cockpit_nose_up_10.png"
    )
    assert tilt == pytest.approx(0.0, abs=2.0)
    assert row - level_row == pytest.approx(_row(pitch_rad, dip_rad) - _row(0.0, dip_rad), abs=6.0)  # down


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
    bank_deg = math.degrees(state_stream.last.euler_rad[0])  # type: ignore[union-attr]
    cockpit_tilt, cockpit_row = _horizon_when_tilted(page, "camera_cockpit.png", bank_deg, 1.5)
    chase_tilt, chase_row = _horizon_when_tilted(second, "camera_chase.png", 0.0, 1.5)
    assert cockpit_tilt == pytest.approx(bank_deg, abs=3.0)  # the pilot's view banks with the turn
    banked_row = _row(climb_rad, dip_rad, math.radians(bank_deg))
    assert cockpit_row == pytest.approx(banked_row, abs=6.0)  # pitched up with the climb, then banked
    assert chase_tilt == pytest.approx(0.0, abs=3.0)  # the chase view stays level
    chase_pitch_rad = -math.atan2(7.0, 28.0 + 6.0)  # scene.chase_camera's defaults: looking down
    assert chase_row == pytest.approx(_row(chase_pitch_rad, dip_rad), abs=6.0)  # the other browser's own

    choose_camera(second, "orbit")
    time.sleep(1.0)
    _pixels(second, "camera_orbit.png")
    choose_camera(page, "free")
    time.sleep(1.0)
    free_tilt, _ = _horizon_when_tilted(page, "camera_free.png", 0.0, 1.5)
    assert free_tilt == pytest.approx(0.0, abs=3.0)  # a free camera taken over from the cockpit is upright
    page.get_by_text("free orbit").wait_for(timeout=5_000)  # type: ignore[attr-defined]
    second.close()
