"""Test harness for the web tests: free ports, a live State stream on a real bus, the viewer process.

The State stream stands in for the sim until the real loop exists: an aircraft flying a right-hand
climbing circle, published from a thread over a real Zenoh session at ~100 Hz.
"""

from __future__ import annotations

import io
import math
import queue
import re
import signal
import subprocess
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest
import zenoh
from PIL import Image

from simulator import bus, messages
from simulator.messages import Controls, LoopStats, PilotInput, State, encode
from tests.helpers import FLIGHTLOOP, REPO, free_port
from web.scene import quaternion_from_euler, rotation_matrix

ARTIFACTS = REPO / "tests" / "artifacts"
G = 9.80665


@dataclass(frozen=True)
class Circle:
    """A right-hand climbing circle starting at the NED origin's north-east, heading north."""

    radius_m: float = 300.0
    tas_mps: float = 60.0
    climb_mps: float = 3.0
    start_altitude_m: float = 300.0

    def state(self, t_s: float, seq: int) -> State:
        """The State at sim time ``t_s``."""
        omega = self.tas_mps / self.radius_m
        psi = omega * t_s
        phi = math.atan(self.tas_mps * omega / G)
        gamma = math.asin(self.climb_mps / self.tas_mps)
        q = quaternion_from_euler(phi, gamma, psi)
        position = (
            self.radius_m * math.sin(psi),
            self.radius_m * (1.0 - math.cos(psi)),
            -(self.start_altitude_m + self.climb_mps * t_s),
        )
        v_ned = (
            self.tas_mps * math.cos(gamma) * math.cos(psi),
            self.tas_mps * math.cos(gamma) * math.sin(psi),
            -self.climb_mps,
        )
        v_body = tuple(float(c) for c in rotation_matrix(q).T @ v_ned)
        return State(
            t_ns=round(t_s * 1e9),
            seq=seq,
            aircraft="test-circle",
            position_ned_m=position,
            lat_deg=0.0,
            lon_deg=0.0,
            h_msl_m=-position[2],
            v_ned_mps=v_ned,
            v_body_mps=v_body,  # type: ignore[arg-type]
            q_body_to_ned=tuple(float(c) for c in q),  # type: ignore[arg-type]
            euler_rad=(phi, gamma, math.atan2(math.sin(psi), math.cos(psi))),
            omega_body_radps=(0.0, 0.0, omega),
            specific_force_body_mps2=(0.0, 0.0, -G / math.cos(phi)),
            force_aero_body_n=(0.0, 0.0, 0.0),
            moment_aero_body_nm=(0.0, 0.0, 0.0),
            force_propulsion_body_n=(0.0, 0.0, 0.0),
            moment_propulsion_body_nm=(0.0, 0.0, 0.0),
            alpha_rad=math.radians(4.0),
            beta_rad=0.0,
            tas_mps=self.tas_mps,
            eas_mps=self.tas_mps,
            cas_mps=self.tas_mps,
            mach=self.tas_mps / 340.3,
            qbar_pa=0.5 * 1.225 * self.tas_mps**2,
            controls=Controls(elevator_rad=-0.05, aileron_rad=0.0, rudder_rad=0.0, throttle=0.6),
        )


@dataclass
class StateStream:
    """Publishes Circle States (and LoopStats at 2 Hz) on ``flightloop/<run>/state`` from a thread."""

    endpoint: str
    run: str
    rate_hz: float = 100.0
    path: Circle = field(default_factory=Circle)
    published: queue.SimpleQueue[State] = field(default_factory=queue.SimpleQueue)
    last: State | None = None
    _stop: threading.Event = field(default_factory=threading.Event)
    _thread: threading.Thread | None = None
    _t0_s: float = 0.0

    def start(self, t0_s: float = 0.0) -> None:
        """Open a session on the bus and start publishing from sim time ``t0_s`` (a new run from 0)."""
        self._t0_s = t0_s
        self._stop.clear()
        self._thread = threading.Thread(target=self._publish, name="state-stream", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        """Stop publishing and close the session."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
            self._thread = None

    def publish_raw(self, topic: str, payload: bytes) -> None:
        """Put arbitrary bytes on a topic (for bad-message tests), from a short-lived session."""
        session = bus.open_session(self.endpoint)
        try:
            publisher = session.declare_publisher(bus.key(self.run, topic))
            _wait_for_subscriber(publisher)
            for _ in range(20):
                publisher.put(payload)
                time.sleep(0.02)
        finally:
            session.close()

    def _publish(self) -> None:
        session = bus.open_session(self.endpoint)
        try:
            state_pub = session.declare_publisher(bus.key(self.run, "state"))
            loop_pub = session.declare_publisher(bus.key(self.run, "loop"))
            _wait_for_subscriber(state_pub)
            dt = 1.0 / self.rate_hz
            start = time.monotonic()
            tick = 0
            while not self._stop.is_set():
                state = self.path.state(self._t0_s + tick * dt, tick)
                state_pub.put(encode(state))
                self.last = state
                if tick % max(1, round(self.rate_hz / 2)) == 0:
                    loop_pub.put(encode(_loop_stats(tick, self.rate_hz)))
                tick += 1
                delay = start + tick * dt - time.monotonic()
                if delay > 0:
                    self._stop.wait(delay)
        finally:
            session.close()


def _wait_for_subscriber(publisher: zenoh.Publisher, timeout_s: float = 10.0) -> None:
    """Block until the publisher has a matching subscriber (the viewer), so nothing is lost."""
    deadline = time.monotonic() + timeout_s
    while not publisher.matching_status.matching and time.monotonic() < deadline:
        time.sleep(0.01)


def _loop_stats(tick: int, rate_hz: float) -> LoopStats:
    return LoopStats(
        t_ns=round(tick / rate_hz * 1e9),
        seq=tick,
        mode="realtime",
        rate_hz=rate_hz,
        ticks=tick,
        window_ticks=round(rate_hz / 2),
        step_mean_us=42.0,
        step_max_us=180.0,
        physics_mean_us=30.0,
        lateness_mean_us=55.0,
        lateness_max_us=400.0,
        overruns=0,
        overruns_total=1,
        slips_total=0,
        slipped_s_total=0.0,
        realtime_factor=1.0,
        rejected_messages_total=0,
    )


@dataclass
class ViewerProcess:
    """A running ``python -m web.viewer`` and the URL it printed."""

    process: subprocess.Popen[str]
    url: str
    run: str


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


def readouts(page: object) -> dict[str, float]:
    """Sim time (s), altitude (m), airspeed (m/s) and loop rate (Hz), read at one moment."""
    text = page.inner_text("body")  # type: ignore[attr-defined]
    units = {"sim time": "s", "altitude": "m", "airspeed": "m/s", "loop rate": "Hz"}
    return {name: number(text, name, unit) for name, unit in units.items()}


def number(text: str, name: str, unit: str) -> float:
    """The number after a readout's name in the page text, e.g. ``sim time  12.34 s``."""
    match = re.search(rf"{re.escape(name)}\s+(-?[0-9.]+)\s*{re.escape(unit)}", text)
    assert match, f"no {name!r} readout on the page; page text: {text[:600]!r}"
    return float(match.group(1))


def scene_pixels(page: object, path: Path) -> np.ndarray:
    png = page.screenshot(clip=SCENE_CLIP)  # type: ignore[attr-defined]
    path.write_bytes(png)
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=np.int16)


def wait_until_in_step(page: object, stream: StateStream, timeout_s: float = 20.0) -> float:
    """Wait until the page's sim time is within 0.5 s of the stream; return how long that took.

    Right after loading, software WebGL (SwiftShader) blocks the page for a few seconds while it
    compiles shaders; the page then catches up on the queued updates.
    """
    start = time.monotonic()
    while True:
        published = stream.last
        shown = readouts(page)["sim time"]
        if published is not None and abs(published.t_ns / 1e9 - shown) < 0.5:
            return time.monotonic() - start
        if time.monotonic() - start > timeout_s:
            pytest.fail(f"page sim time {shown} s never caught up with the stream ({published})")
        time.sleep(0.2)


def open_viewer(page: object, viewer: ViewerProcess) -> None:
    page.goto(viewer.url)  # type: ignore[attr-defined]
    page.add_style_tag(content=HIDE_NOTIFICATIONS)  # type: ignore[attr-defined]


def start_fly(endpoint: str, run: str) -> tuple[subprocess.Popen[str], dict[str, str]]:
    """Start ``flightloop fly`` (sim + viewer, real time); return it and its URLs by name.

    The names are those the viewer prints, ``viewer`` (the 3D view) and ``cockpit`` (the PFD page).
    """
    return start_with_urls(["fly", "--bus", endpoint, "--run", run, "--port", str(free_port())])


def start_with_urls(arguments: list[str]) -> tuple[subprocess.Popen[str], dict[str, str]]:
    """Start ``flightloop <arguments>`` (fly or view); wait for the viewer and cockpit URLs it prints."""
    process = subprocess.Popen(
        [*FLIGHTLOOP, *arguments], cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
    )
    lines: queue.SimpleQueue[str] = queue.SimpleQueue()
    threading.Thread(target=lambda: [lines.put(line) for line in process.stdout], daemon=True).start()
    deadline = time.monotonic() + 30
    seen, urls = [], {}
    while time.monotonic() < deadline and process.poll() is None and len(urls) < 2:
        try:
            line = lines.get(timeout=0.5)
        except queue.Empty:
            continue
        seen.append(line)
        for name in ("viewer", "cockpit"):
            if line.startswith(f"{name}: http://"):
                urls[name] = line.split(" ", 1)[1].strip()
    if len(urls) < 2:
        process.kill()
        pytest.fail(f"{arguments[0]} did not start its viewer and cockpit; output: {''.join(seen)!r}")
    return process, urls


def stop_fly(process: subprocess.Popen[str]) -> int:
    """SIGTERM a fly (or view) process and return its exit code (killed if it does not stop in 30 s)."""
    process.send_signal(signal.SIGTERM)
    try:
        return process.wait(timeout=30)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait()
        return -9


class BusWatch:
    """The latest State and every PilotInput of the run, as another node on the bus sees them."""

    def __init__(self, session: zenoh.Session, run: str) -> None:
        self.state: State | None = None
        self.inputs: list[tuple[float, PilotInput]] = []
        self._subscriber = session.declare_subscriber(bus.key(run, "**"), self._on_sample)

    def _on_sample(self, sample: zenoh.Sample) -> None:
        topic = str(sample.key_expr).rsplit("/", 1)[-1]
        if topic == "state":
            self.state = messages.decode(sample.payload.to_bytes(), State)
        elif topic == "pilot":
            self.inputs.append((time.monotonic(), messages.decode(sample.payload.to_bytes(), PilotInput)))


def shown(page: object, element: str) -> float:
    """The number shown in a readout of the page (e.g. ``alt_ft`` shows ``3281 ft``)."""
    text = page.inner_text(f"#{element}")  # type: ignore[attr-defined]
    match = re.search(r"-?\d+(\.\d+)?", text)
    assert match, f"#{element} shows {text!r}"
    return float(match.group())


def shown_now(page: object, element: str) -> float:
    """Like :func:`shown`, but NaN while the readout shows no number yet (for ``wait_until``)."""
    text = page.inner_text(f"#{element}")  # type: ignore[attr-defined]
    match = re.search(r"-?\d+(\.\d+)?", text)
    return float(match.group()) if match else float("nan")


def choose_camera(page: object, mode: str) -> None:
    """Pick a camera mode in the viewer page's own dropdown (a viser per-client GUI element)."""
    page.get_by_role("combobox", name="camera", exact=True).click()  # type: ignore[attr-defined]
    page.get_by_role("option", name=mode, exact=True).click()  # type: ignore[attr-defined]


def horizon_line(pixels: np.ndarray, centre_column: float) -> tuple[float, float]:
    """The sky/ground boundary in a screenshot: its angle (deg, counter-clockwise positive) and its row
    (px from the top) at ``centre_column`` (the viewport's centre, which may lie outside the picture).

    Per column, the horizon is the first pixel from the top that is ground-coloured (greener than
    blue; the sky is bluer than green); a line is fitted through those rows, refitted without the
    columns more than 8 px off (the aircraft, the grid's dark lines). The split is at green = blue, half
    way between the two colours that meet at the horizon: the far ground disc, seen at grazing light,
    is only ~7 levels greener than blue (227, 231, 224), the sky's lowest band ~6 bluer (208, 214, 220).
    (A margin of 6 put the split on the disc's own colour, so a 1-level difference with the heading
    moved the horizon found by the disc band's 8 px.)
    """
    ground = pixels[..., 1] > pixels[..., 2]
    columns = np.flatnonzero(ground.any(axis=0))
    assert len(columns) > pixels.shape[1] // 3, "no horizon in the picture"
    rows = ground[:, columns].argmax(axis=0).astype(float)
    keep = np.ones(len(columns), dtype=bool)
    for _ in range(3):
        slope, offset = np.polyfit(columns[keep], rows[keep], 1)
        keep = np.abs(rows - (slope * columns + offset)) < 8.0
    return float(np.degrees(np.arctan(-slope))), float(slope * centre_column + offset)
