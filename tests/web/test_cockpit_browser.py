"""The cockpit page in Chromium against ``flightloop fly``: the PFD shows the sim, and the keyboard
and a gamepad (injected through the page's Gamepad API) fly it through the pilot's input mapping (dead
zone, trim) set on the page; the autopilot-disconnect button sends its command. Screenshots go to
tests/artifacts/.
"""

from __future__ import annotations

import itertools
import math

import pytest
from viewer_harness import ARTIFACTS, BusWatch, shown, shown_now, start_fly, start_with_urls, stop_fly

from pilot_models.input_mapping import AxisMapping, shape_axis
from simulator import bus
from simulator.sim_node import HUMAN_INPUT_TIMEOUT_S
from tests.helpers import free_port, wait_until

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
        assert wait_until(lambda: shown_now(page, "sent_pitch") > 0.9)  # as the server echoes it
        assert wait_until(lambda: shown(page, "elevator_deg") < (trim.elevator_rad - 0.1) * 57.3)
        page.screenshot(path=str(ARTIFACTS / f"cockpit_view_{view}_2_pulling.png"))  # type: ignore[attr-defined]
        page.keyboard.up("ArrowDown")  # type: ignore[attr-defined]
        assert wait_until(lambda: abs(watch.state.controls.elevator_rad - trim.elevator_rad) < 1e-9)
        # B holds the wheel brakes: the sim applies them, the page shows it, and releases them after.
        page.keyboard.down("KeyB")  # type: ignore[attr-defined]
        assert wait_until(lambda: watch.state.controls.brake == 1.0)
        assert wait_until(lambda: shown(page, "brake_applied") == 1.0)
        page.keyboard.up("KeyB")  # type: ignore[attr-defined]
        assert wait_until(lambda: watch.state.controls.brake == 0.0)
        assert wait_until(lambda: watch.inputs[-1][0] - watch.inputs[0][0] > 2.0)  # 2 s of keyboard frames
        arrivals = [t for t, _ in watch.inputs]
        rate_hz = (len(arrivals) - 1) / (arrivals[-1] - arrivals[0])
        longest_gap_s = max(b - a for a, b in itertools.pairwise(arrivals))
        print(f"view {view}: keyboard frames at {rate_hz:.1f} Hz, longest gap {longest_gap_s:.3f} s")
        if view == "off":  # with the 3D view, software WebGL (no GPU here) starves the page's timers
            # The page sends at 50 Hz while a control is held (30 Hz and more in earlier runs, 19.8 in one
            # fresh-clone CI run on 2 busy cores). What the sim needs is a frame well within its timeout,
            # or it flies without the human: a steady stream, not a rate.
            assert rate_hz >= 10.0 and longest_gap_s < HUMAN_INPUT_TIMEOUT_S / 2
        assert all(i.source == "browser-keyboard" for _, i in watch.inputs)

        # Gamepad plugged in, left stick to the right: rolls right (negative aileron at the sim).
        page.evaluate("window.__pad.connected = true; window.__pad.axes[0] = 0.6")  # type: ignore[attr-defined]
        assert wait_until(lambda: watch.state.controls.aileron_rad < trim.aileron_rad - 0.1)
        assert watch.inputs[-1][1].source == "browser-gamepad"
        mapped = shape_axis(AxisMapping(), 0.6)  # through the default 5 % dead zone: 0.579
        assert watch.inputs[-1][1].stick_roll == pytest.approx(mapped)
        assert wait_until(
            lambda: shown(page, "raw_roll") == 0.6 and abs(shown(page, "sent_roll") - mapped) < 1e-3
        )
        assert wait_until(lambda: shown(page, "roll_deg") > 10.0)  # and the PFD shows the bank
        # Right trigger opens the throttle from the sim's trim value.
        page.evaluate("window.__pad.buttons[7] = {pressed: true, value: 1}")  # type: ignore[attr-defined]
        assert wait_until(lambda: watch.state.controls.throttle > trim.throttle + 0.1)
        page.screenshot(path=str(ARTIFACTS / f"cockpit_view_{view}_3_gamepad_roll.png"))  # type: ignore[attr-defined]

        # The mapping is the page's to set: a 0.7 dead zone on roll swallows the 0.6 stick.
        page.fill("#dead_zone_roll", "0.7")  # type: ignore[attr-defined]
        page.dispatch_event("#dead_zone_roll", "change")  # type: ignore[attr-defined]
        assert wait_until(lambda: watch.inputs[-1][1].stick_roll == 0.0)
        # Pitch trim, 0.01 a press: three presses of End (nose up), then the d-pad's down held (it repeats
        # every 250 ms while held, so it trims at least once more).
        page.evaluate("document.activeElement.blur()")  # type: ignore[attr-defined]  # keys fly again
        for _ in range(3):
            page.keyboard.press("End")  # type: ignore[attr-defined]
        assert wait_until(lambda: watch.inputs[-1][1].stick_pitch == pytest.approx(0.03))
        page.evaluate("window.__pad.buttons[13] = {pressed: true, value: 1}")  # type: ignore[attr-defined]
        assert wait_until(lambda: watch.inputs[-1][1].stick_pitch > 0.035)
        page.evaluate("window.__pad.buttons[13] = {pressed: false, value: 0}")  # type: ignore[attr-defined]
        assert wait_until(lambda: shown(page, "trim_pitch") == round(watch.inputs[-1][1].stick_pitch, 2))
        # Autopilot disconnect: the command goes to the sim and its answer shows.
        page.click("#ap_disconnect")  # type: ignore[attr-defined]
        reply = lambda: page.inner_text("#command_reply")  # type: ignore[attr-defined]  # noqa: E731
        assert wait_until(lambda: reply().startswith("autopilot")), (reply(), page.inner_text("#error"))  # type: ignore[attr-defined]
        page.screenshot(path=str(ARTIFACTS / f"cockpit_view_{view}_4_mapping.png"))  # type: ignore[attr-defined]
    finally:
        session.close()
        code = stop_fly(process)
    assert code == 0


def test_the_flap_lever_moves_the_flaps_a_setting_at_a_time(page: object, endpoint: str) -> None:
    """On the C172 (settings 0, 10, 20, 30° from ``/aircraft.json``) ``]`` twice puts the lever at 20°:
    the sim runs the flaps down to it at their speed and the page shows lever, sent and applied; ``[``
    then takes them back to 10° (the button). ``/aircraft.json`` gives the Navion no settings (no flaps:
    the lever does nothing there) and an unknown key a 404."""
    run = "cockpit-flaps"
    process, urls = start_with_urls(
        ["fly", "--bus", endpoint, "--run", run, "--port", str(free_port()), "--aircraft", "c172"]
    )
    session = bus.open_session(endpoint)
    watch = BusWatch(session, run)
    try:
        page.goto(urls["cockpit"] + "?view=off")  # type: ignore[attr-defined]
        page.get_by_text(f"live · run {run}").wait_for(timeout=30_000)  # type: ignore[attr-defined]
        assert wait_until(lambda: watch.state is not None and page.inner_text("#flaps_applied") == "0.0°")  # type: ignore[attr-defined]
        assert watch.state.controls.flap_rad == 0.0
        assert wait_until(lambda: page.evaluate("flapSettings.length") == 4)  # type: ignore[attr-defined]
        for _ in range(2):
            page.keyboard.press("]")  # type: ignore[attr-defined]
        assert wait_until(lambda: watch.inputs and watch.inputs[-1][1].flaps_deg == 20.0)
        assert wait_until(lambda: watch.state.controls.flap_rad == pytest.approx(math.radians(20.0)), 10.0)
        assert wait_until(lambda: page.inner_text("#flaps_applied") == "20.0°")  # type: ignore[attr-defined]
        assert page.inner_text("#raw_flaps") == "20°" and page.inner_text("#sent_flaps") == "20°"  # type: ignore[attr-defined]
        page.click("#flaps_up")  # type: ignore[attr-defined]
        assert wait_until(lambda: watch.state.controls.flap_rad == pytest.approx(math.radians(10.0)), 10.0)
        page.screenshot(path=str(ARTIFACTS / "cockpit_flaps_10.png"))  # type: ignore[attr-defined]
        reply = page.evaluate("fetch('/aircraft.json?key=navion').then((r) => r.json())")  # type: ignore[attr-defined]
        assert reply["flap_settings_deg"] == [] and reply["name"] == "Ryan Navion"
        missing = page.evaluate("fetch('/aircraft.json?key=zeppelin').then((r) => r.status)")  # type: ignore[attr-defined]
        assert missing == 404
    finally:
        session.close()
        code = stop_fly(process)
    assert code == 0
