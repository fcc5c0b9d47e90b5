"""The cockpit page in Chromium against ``flightloop fly``: the PFD shows the sim, and the keyboard
and a gamepad (injected through the page's Gamepad API) fly it. Screenshots go to tests/artifacts/.
"""

from __future__ import annotations

import pytest
from viewer_harness import ARTIFACTS, BusWatch, shown, start_fly, stop_fly

from simulator import bus
from tests.helpers import wait_until

pytestmark = pytest.mark.browser
RUN = "cockpit"

FAKE_GAMEPAD = """
window.__pad = {id: "test pad", index: 0, connected: false, mapping: "standard", timestamp: 0,
                axes: [0, 0, 0, 0], buttons: Array.from({length: 17}, () => ({pressed: false, value: 0}))};
navigator.getGamepads = () => [window.__pad];
"""


@pytest.mark.parametrize("view", ["off", "on"])
def test_the_cockpit_shows_the_sim_and_flies_it_by_keyboard_and_gamepad(
    page: object, endpoint: str, view: str
) -> None:
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    process, urls = start_fly(endpoint, RUN)
    session = bus.open_session(endpoint)
    watch = BusWatch(session, RUN)
    try:
        page.add_init_script(FAKE_GAMEPAD)  # type: ignore[attr-defined]
        page.goto(urls["cockpit"] + "?view=" + view)  # type: ignore[attr-defined]
        page.get_by_text(f"live · run {RUN}").wait_for(timeout=30_000)  # type: ignore[attr-defined]
        assert wait_until(lambda: watch.state is not None)
        trim = watch.state.controls
        assert shown(page, "alt_ft") == pytest.approx(1000.0 / 0.3048, abs=10.0)
        assert shown(page, "tas_kt") == pytest.approx(53.6 * 3600 / 1852, abs=0.5)
        assert watch.inputs == []  # the page is silent until the pilot touches a control
        page.screenshot(path=str(ARTIFACTS / f"cockpit_view_{view}_1_trim.png"))  # type: ignore[attr-defined]

        # Keyboard: hold the down arrow (pull) for a second; the sim's elevator goes trailing edge up.
        page.keyboard.down("ArrowDown")  # type: ignore[attr-defined]
        assert wait_until(lambda: watch.state.controls.elevator_rad < trim.elevator_rad - 0.1)
        # The page shows what it sent and what the sim applied (a busy page may lag the bus a little).
        assert wait_until(lambda: shown(page, "sent_pitch") > 0.9)
        assert wait_until(lambda: shown(page, "elevator_deg") < (trim.elevator_rad - 0.1) * 57.3)
        page.screenshot(path=str(ARTIFACTS / f"cockpit_view_{view}_2_pulling.png"))  # type: ignore[attr-defined]
        page.keyboard.up("ArrowDown")  # type: ignore[attr-defined]
        assert wait_until(lambda: abs(watch.state.controls.elevator_rad - trim.elevator_rad) < 1e-9)
        assert wait_until(lambda: watch.inputs[-1][0] - watch.inputs[0][0] > 2.0)  # 2 s of keyboard frames
        arrivals = [t for t, _ in watch.inputs]
        rate_hz = (len(arrivals) - 1) / (arrivals[-1] - arrivals[0])
        if view == "off":  # with the 3D view, software WebGL (no GPU here) starves the page's timers
            assert rate_hz >= 30.0  # the page sends at 50 Hz; >= 30 Hz leaves room for a busy host
        assert all(i.source == "browser-keyboard" for _, i in watch.inputs)

        # Gamepad plugged in, left stick to the right: rolls right (negative aileron at the sim).
        page.evaluate("window.__pad.connected = true; window.__pad.axes[0] = 0.6")  # type: ignore[attr-defined]
        assert wait_until(lambda: watch.state.controls.aileron_rad < trim.aileron_rad - 0.1)
        assert watch.inputs[-1][1].source == "browser-gamepad"
        assert watch.inputs[-1][1].stick_roll == pytest.approx(0.6)
        assert wait_until(lambda: shown(page, "roll_deg") > 10.0)  # and the PFD shows the bank
        # Right trigger opens the throttle from the sim's trim value.
        page.evaluate("window.__pad.buttons[7] = {pressed: true, value: 1}")  # type: ignore[attr-defined]
        assert wait_until(lambda: watch.state.controls.throttle > trim.throttle + 0.1)
        page.screenshot(path=str(ARTIFACTS / f"cockpit_view_{view}_3_gamepad_roll.png"))  # type: ignore[attr-defined]
    finally:
        session.close()
        code = stop_fly(process)
    assert code == 0
