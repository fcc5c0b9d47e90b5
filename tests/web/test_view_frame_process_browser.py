"""The cockpit page's 3D view frame runs in a renderer process of its own, in Chromium.

The view (viser) is served from the same host as the cockpit page on another port: the same site, which
Chromium puts in the page's process unless the page asks for an origin-keyed one
(``Origin-Agent-Cluster: ?1``, web/cockpit.py). Out of the page's process, the frame is a target of its
own in the DevTools protocol (type ``iframe``), which is what is checked; in the page's process it would
not be listed. A plain page stands in for the viewer, so no WebGL is needed.
"""

from __future__ import annotations

import http.server
import threading
import time
from collections.abc import Iterator

import pytest
import zenoh

from tests.helpers import free_port
from web.cockpit import CockpitServer

pytestmark = pytest.mark.browser


class _Plain(http.server.BaseHTTPRequestHandler):
    def do_GET(self) -> None:
        body = b"<!doctype html><title>stand-in view</title><p>view</p>"
        self.send_response(200)
        self.send_header("Content-Type", "text/html")
        self.send_header("Content-Length", str(len(body)))
        self.end_headers()
        self.wfile.write(body)

    def log_message(self, *_: object) -> None:
        pass


@pytest.fixture
def view_url() -> Iterator[str]:
    server = http.server.ThreadingHTTPServer(("127.0.0.1", free_port()), _Plain)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    yield f"http://127.0.0.1:{server.server_port}/"
    server.shutdown()
    server.server_close()


def test_the_view_frame_has_a_renderer_process_of_its_own(
    session: zenoh.Session, view_url: str, page: object
) -> None:
    cockpit = CockpitServer(session, "viewproc", "127.0.0.1", free_port(), view_url=view_url)
    cockpit.start()
    try:
        page.goto(cockpit.url)  # type: ignore[attr-defined]
        frame = page.frame_locator("#view")  # type: ignore[attr-defined]
        frame.get_by_text("view", exact=True).wait_for(timeout=20_000)
        devtools = page.context.browser.new_browser_cdp_session()  # type: ignore[attr-defined]
        deadline = time.monotonic() + 10.0
        while True:
            targets = devtools.send("Target.getTargets")["targetInfos"]
            frames = [t["url"] for t in targets if t["type"] == "iframe"]
            if view_url in frames or time.monotonic() > deadline:
                break
            time.sleep(0.2)
        assert frames == [view_url], f"the view frame is not out of process; targets: {targets}"
    finally:
        cockpit.close()
