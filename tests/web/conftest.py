"""Fixtures for the web tests (the harness itself is in viewer_harness.py)."""

from __future__ import annotations

import os
import queue
import shutil
import subprocess
import threading
import time
from collections.abc import Iterator

import pytest
from viewer_harness import CHROMIUM, CHROMIUM_ARGS, REPO, VIEWPORT, StateStream, ViewerProcess

from tests.helpers import FLIGHTLOOP, free_port


@pytest.fixture
def viewer_process(endpoint: str) -> Iterator[ViewerProcess]:
    """Start the viewer node on the test's bus; always terminated (then killed) in teardown."""
    run = "webtest"
    port = free_port()
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    process = subprocess.Popen(
        [*FLIGHTLOOP, "view", "--bus", endpoint, "--run", run, "--port", str(port)],
        cwd=REPO,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        env=env,
    )
    lines: queue.SimpleQueue[str] = queue.SimpleQueue()

    def pump() -> None:
        assert process.stdout is not None
        for line in process.stdout:
            lines.put(line)

    threading.Thread(target=pump, daemon=True).start()
    try:
        url = ""
        deadline = time.monotonic() + 20.0
        seen: list[str] = []
        while not url:
            remaining = deadline - time.monotonic()
            if remaining <= 0 or process.poll() is not None:
                pytest.fail(f"viewer did not print its URL; output: {''.join(seen)!r}")
            try:
                line = lines.get(timeout=min(remaining, 0.5))
            except queue.Empty:
                continue
            seen.append(line)
            if line.startswith("viewer: http://"):
                url = line.split(" ", 1)[1].strip()
        yield ViewerProcess(process=process, url=url, run=run)
    finally:
        if process.poll() is None:
            process.terminate()
            try:
                process.wait(timeout=10.0)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait(timeout=5.0)


@pytest.fixture
def state_stream(viewer_process: ViewerProcess, endpoint: str) -> Iterator[StateStream]:
    """A live ~100 Hz State stream on the viewer's bus and run; stopped in teardown."""
    stream = StateStream(endpoint=endpoint, run=viewer_process.run)
    stream.start()
    try:
        yield stream
    finally:
        stream.stop()


@pytest.fixture
def page() -> Iterator[object]:
    """A Chromium page (headless, software WebGL); skipped without chromium unless CI is set."""
    executable = shutil.which("chromium") or (str(CHROMIUM) if CHROMIUM.exists() else None)
    if executable is None:
        if os.environ.get("CI"):
            pytest.fail("chromium is not installed (/usr/bin/chromium) and CI is set")
        pytest.skip("chromium is not installed (/usr/bin/chromium): apt-get install chromium")
    sync_api = pytest.importorskip("playwright.sync_api")
    with sync_api.sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=executable, args=CHROMIUM_ARGS)
        try:
            yield browser.new_page(viewport=VIEWPORT)
        finally:
            browser.close()
