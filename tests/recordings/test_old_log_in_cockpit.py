"""An old log (State schema version 1) replayed to the cockpit page in Chromium: the PFD shows its
upgraded air data (EAS and CAS derived on read) and no error. Screenshot in tests/artifacts/."""

from __future__ import annotations

import os
import shutil
import subprocess

import pytest

from recordings.upgrade import Upgrader
from simulator.messages import State, decode
from tests.helpers import FLIGHTLOOP, REPO, free_port, wait_until
from tests.web.viewer_harness import ARTIFACTS, CHROMIUM_ARGS, VIEWPORT, shown_now, start_with_urls, stop_fly

pytestmark = pytest.mark.browser
OLD_LOG = REPO / "tests" / "data" / "old_logs" / "navion-3-2-1-1-18ecec3.mcap"
KT_PER_MPS = 3600 / 1852


def test_the_cockpit_shows_an_old_log_replay(endpoint: str) -> None:
    executable = shutil.which("chromium")
    if executable is None:
        if os.environ.get("CI"):
            pytest.fail("chromium is not installed (/usr/bin/chromium) and CI is set")
        pytest.skip("chromium is not installed (/usr/bin/chromium): apt-get install chromium")
    sync_api = pytest.importorskip("playwright.sync_api")
    states = [decode(p, State) for t, _l, _p, p in Upgrader(OLD_LOG).read() if t.endswith("/state")]
    cas_kt = [s.cas_mps * KT_PER_MPS for s in states]
    eas_kt = [s.eas_mps * KT_PER_MPS for s in states]
    view, urls = start_with_urls(["view", "--bus", endpoint, "--run", "old", "--port", str(free_port())])
    replay = subprocess.Popen(
        [*FLIGHTLOOP, "replay", str(OLD_LOG), "--loop", "--run", "old", "--bus", endpoint,
         "--wait-for", "viewer"],
        cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        with sync_api.sync_playwright() as playwright:
            browser = playwright.chromium.launch(executable_path=executable, args=CHROMIUM_ARGS)
            try:
                page = browser.new_page(viewport=VIEWPORT)
                page.goto(urls["cockpit"] + "?view=off")
                assert wait_until(lambda: shown_now(page, "cas_kt") > 0, timeout_s=30)
                for _ in range(3):  # a few moments of the looping replay
                    cas, eas = shown_now(page, "cas_kt"), shown_now(page, "eas_kt")
                    assert min(cas_kt) - 0.1 <= cas <= max(cas_kt) + 0.1
                    assert min(eas_kt) - 0.1 <= eas <= max(eas_kt) + 0.1
                    page.wait_for_timeout(300)
                assert page.inner_text("#error") == ""
                ARTIFACTS.mkdir(parents=True, exist_ok=True)
                page.screenshot(path=str(ARTIFACTS / "cockpit_old_log_replay.png"))
            finally:
                browser.close()
    finally:
        replay.terminate()
        replay.communicate(timeout=20)
        assert stop_fly(view) == 0
