"""Run control from the cockpit page in Chromium: the buttons pause, resume and reset a live sim; a
command nobody answers shows its error; the autopilot panel engages altitude hold (typed in feet) and
its refusal of an out-of-range target shows; turbulence is switched and a cueing switch without a
platform is refused; the live plot follows a chosen State field; against a replay
the page plays, pauses, changes speed and seeks with the timeline. Screenshots go to tests/artifacts/.
"""

from __future__ import annotations

import subprocess
import time
from pathlib import Path

import pytest
from viewer_harness import ARTIFACTS, BusWatch, shown, start_fly, start_with_urls, stop_fly

from simulator import bus
from tests.helpers import FLIGHTLOOP, REPO, free_port, wait_until

pytestmark = pytest.mark.browser


def reply_text(page: object) -> str:
    return page.inner_text("#command_reply")  # type: ignore[attr-defined]


def sim_time_s(page: object) -> float:
    """The page's sim time, s (NaN before the first State)."""
    text = page.inner_text("#sim_time")  # type: ignore[attr-defined]
    return float(text.split()[0]) if text[:1].isdigit() else float("nan")


def click_and_wait_reply(page: object, button: str, expected: str, timeout_s: float = 20.0) -> str:
    page.evaluate("document.getElementById('command_reply').textContent = ''")  # type: ignore[attr-defined]
    page.click(f"#{button}")  # type: ignore[attr-defined]
    assert wait_until(lambda: expected in reply_text(page), timeout_s), reply_text(page)
    return reply_text(page)


def test_pause_resume_reset_from_the_page_and_an_unanswered_command_shows_its_error(
    page: object, endpoint: str
) -> None:
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    run = "runctl"
    process, urls = start_fly(endpoint, run)
    session = bus.open_session(endpoint)
    watch = BusWatch(session, run)
    try:
        page.goto(urls["cockpit"] + "?view=off")  # type: ignore[attr-defined]
        page.get_by_text(f"live · run {run}").wait_for(timeout=30_000)  # type: ignore[attr-defined]
        assert wait_until(lambda: page.inner_text("#run_node") == "sim")  # type: ignore[attr-defined]
        assert wait_until(lambda: shown(page, "sim_time") > 1.0)

        click_and_wait_reply(page, "cmd_pause", "pause: ok")
        assert "paused" in reply_text(page)
        time.sleep(0.5)  # let the last states in flight arrive
        page_t, bus_t = shown(page, "sim_time"), watch.state.t_ns
        time.sleep(1.5)
        assert shown(page, "sim_time") == page_t and watch.state.t_ns == bus_t  # stopped, on both
        assert wait_until(lambda: "paused" in page.inner_text("#status"))  # type: ignore[attr-defined]
        page.screenshot(path=str(ARTIFACTS / "run_control_1_paused.png"))  # type: ignore[attr-defined]

        click_and_wait_reply(page, "cmd_resume", "resume: ok")
        assert wait_until(lambda: shown(page, "sim_time") > page_t + 1.0)
        assert watch.state.t_ns > bus_t

        # Reset puts the airframe back at its trim point (sim time runs on): north of the start again.
        north_m = watch.state.position_ned_m[0]
        assert north_m > 100.0
        click_and_wait_reply(page, "cmd_reset", "reset: ok")
        assert wait_until(lambda: watch.state.position_ned_m[0] < north_m - 80.0)
        assert wait_until(lambda: "reset: airframe back at its" in page.inner_text("#last_event"))  # type: ignore[attr-defined]

        page.evaluate("window.flightloopCommand('seek', {t_s: 1.0})")  # type: ignore[attr-defined]
        assert wait_until(lambda: "seek failed" in reply_text(page)), reply_text(page)
        assert f"no node of run '{run}' answered 'seek'" in reply_text(page)
        page.evaluate("window.flightloopCommand('warp')")  # type: ignore[attr-defined]
        assert wait_until(lambda: "unknown command 'warp'" in reply_text(page)), reply_text(page)
        page.screenshot(path=str(ARTIFACTS / "run_control_2_error.png"))  # type: ignore[attr-defined]

        # Autopilot: altitude hold at 3609 ft (1100 m), typed in feet, sent in metres; the sim's first
        # autopilot command designs its law (seconds), then the reply and the status topic show the mode.
        page.fill("#ap_altitude", "3609")  # type: ignore[attr-defined]
        click_and_wait_reply(page, "ap_altitude_set", "autopilot: ok", timeout_s=60)
        assert wait_until(lambda: "altitude" in page.inner_text("#ap_engaged"))  # type: ignore[attr-defined]
        status = page.evaluate("window.flightloopAutopilot()")  # type: ignore[attr-defined]
        assert status["targets"]["altitude_m"] == pytest.approx(3609 * 0.3048, abs=1e-6)  # ft to m, once
        assert wait_until(lambda: watch.state.position_ned_m[2] < -1005.0, 30)  # climbing to it
        page.screenshot(path=str(ARTIFACTS / "run_control_3_autopilot.png"))  # type: ignore[attr-defined]
        pfd = page.locator("#pfd")  # type: ignore[attr-defined]  # the annunciator and the altitude bug
        pfd.screenshot(path=str(ARTIFACTS / "run_control_3_autopilot_pfd.png"))
        page.fill("#ap_altitude", "40000")  # type: ignore[attr-defined]  # beyond the law's range
        refused = click_and_wait_reply(page, "ap_altitude_set", "autopilot failed")
        assert "altitude_m" in refused, refused
        click_and_wait_reply(page, "ap_disconnect", "autopilot: ok")
        assert wait_until(lambda: page.inner_text("#ap_engaged") == "none")  # type: ignore[attr-defined]

        # Turbulence and cueing: one the sim takes, one it refuses (this run has no motion platform).
        page.select_option("#turbulence_severity", "moderate")  # type: ignore[attr-defined]
        click_and_wait_reply(page, "turbulence_set", "turbulence: ok · turbulence moderate")
        assert page.inner_text("#turbulence_now") == "moderate"  # type: ignore[attr-defined]
        refused = click_and_wait_reply(page, "cueing_set", "cueing failed")
        assert "no motion platform" in refused, refused
        page.screenshot(path=str(ARTIFACTS / "run_control_4_turbulence_cueing.png"))  # type: ignore[attr-defined]

        # The live plot: any numeric State field, from a list made from the State the page receives.
        options = page.eval_on_selector_all("#plot_field option", "os => os.map(o => o.value)")  # type: ignore[attr-defined]
        assert {"h_msl_m", "position_ned_m[0]", "controls.elevator_rad", "omega_body_radps[2]"} <= set(
            options
        )
        page.select_option("#plot_field", "position_ned_m[0]")  # type: ignore[attr-defined]
        time.sleep(2.0)
        points = page.evaluate("window.flightloopPlot.points")  # type: ignore[attr-defined]
        assert len(points) > 20 and points[-1][1] > points[0][1] + 50.0  # flying north at ~54 m/s
        assert abs(points[-1][1] - watch.state.position_ned_m[0]) < 20.0
        assert page.inner_text("#plot_range").startswith("min ")  # type: ignore[attr-defined]
        page.locator("#plot").scroll_into_view_if_needed()  # type: ignore[attr-defined]
        page.screenshot(path=str(ARTIFACTS / "cockpit_plot.png"))  # type: ignore[attr-defined]

        # Load: another aircraft from the page flies from the sim's next tick; an unknown one is refused.
        page.fill("#load_aircraft", "concorde")  # type: ignore[attr-defined]
        refused = click_and_wait_reply(page, "load_aircraft_go", "load failed")
        assert "unknown aircraft 'concorde'; available: c172, f16" in refused, refused
        page.fill("#load_aircraft", "f16")  # type: ignore[attr-defined]
        click_and_wait_reply(page, "load_aircraft_go", "flying aircraft f16")
        assert wait_until(lambda: watch.state.aircraft == "f16")
        assert wait_until(lambda: abs(shown(page, "alt_ft") - 3048.0 / 0.3048) < 50.0)  # the F-16's trim
        page.screenshot(path=str(ARTIFACTS / "run_control_5_loaded_f16.png"))  # type: ignore[attr-defined]
    finally:
        session.close()
        code = stop_fly(process)
    assert code == 0


@pytest.fixture
def recording(endpoint: str, tmp_path: Path) -> Path:
    """A 5 s Navion flight recorded as fast as possible."""
    path = tmp_path / "flight.mcap"
    subprocess.run(
        [*FLIGHTLOOP, "fly", "--headless", "--fast", "--duration", "5", "--record", str(path),
         "--bus", endpoint, "--run", "rec"],
        cwd=REPO, check=True, capture_output=True, timeout=120,
    )  # fmt: skip
    return path


def test_the_page_plays_pauses_speeds_and_seeks_a_replay(
    page: object, endpoint: str, recording: Path
) -> None:
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    run = "replayctl"
    viewer, urls = start_with_urls(["view", "--bus", endpoint, "--run", run, "--port", str(free_port())])
    replay = subprocess.Popen(
        [*FLIGHTLOOP, "replay", str(recording), "--paused", "--run", run, "--bus", endpoint],
        cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
    )  # fmt: skip
    try:
        page.goto(urls["cockpit"] + "?view=off")  # type: ignore[attr-defined]
        assert wait_until(lambda: page.is_visible("#replay"), 30)  # type: ignore[attr-defined]
        assert page.inner_text("#run_node") == "replay (paused)"  # type: ignore[attr-defined]
        assert page.inner_text("#replay_play") == "play"  # type: ignore[attr-defined]
        # paused at 0 s, the timeline already spans the whole log: the replay says where it ends
        assert wait_until(lambda: float(page.get_attribute("#timeline", "max")) > 4.5)  # type: ignore[attr-defined]

        page.select_option("#replay_speed", "2")  # type: ignore[attr-defined]
        assert wait_until(lambda: "speed: ok" in reply_text(page) and "×2" in reply_text(page)), reply_text(
            page
        )
        click_and_wait_reply(page, "replay_play", "resume: ok")
        assert wait_until(lambda: sim_time_s(page) > 3.0)  # 5 s of flight at x2
        click_and_wait_reply(page, "replay_play", "pause: ok")
        assert wait_until(lambda: page.inner_text("#replay_play") == "play")  # type: ignore[attr-defined]
        late = shown(page, "sim_time")
        page.screenshot(path=str(ARTIFACTS / "replay_1_paused.png"))  # type: ignore[attr-defined]

        # Scrub back to 1 s: the reply says where the replay is, and playing goes on from there.
        page.evaluate(  # type: ignore[attr-defined]
            "const t = document.getElementById('timeline'); t.value = '1';"
            "t.dispatchEvent(new Event('input')); t.dispatchEvent(new Event('change'));"
        )
        assert wait_until(lambda: "seek: ok · t 1.00 s" in reply_text(page)), reply_text(page)
        click_and_wait_reply(page, "replay_play", "resume: ok")
        assert wait_until(lambda: shown(page, "sim_time") < late - 1.0)
        click_and_wait_reply(page, "replay_play", "pause: ok")
        page.screenshot(path=str(ARTIFACTS / "replay_2_seeked.png"))  # type: ignore[attr-defined]

        page.evaluate("window.flightloopCommand('seek', {t_s: 99})")  # type: ignore[attr-defined]
        assert wait_until(
            lambda: "seek failed" in reply_text(page) and "outside the recording" in reply_text(page)
        )
    finally:
        replay.terminate()
        replay.wait(timeout=10)
        code = stop_fly(viewer)
    assert code == 0
