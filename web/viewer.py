"""The viewer node: a viser 3D view of a run, fed from the Zenoh bus (``flightloop view``).

It subscribes to ``flightloop/<run>/state`` (:class:`~simulator.messages.State`) and
``flightloop/<run>/loop`` (:class:`~simulator.messages.LoopStats`), keeping only the *latest* sample
of each (a Zenoh ring channel of depth 1: the sim may publish at 2 kHz, the view draws at ~30 Hz,
and nothing in Zenoh's threads waits on us). A paced loop in the main thread decodes the latest
samples and updates the browser: the aeroplane's pose and control surfaces, a flight-path trail, the
sky and ground around it, each browser's camera and the readouts.

Frames: the viser world is NED (see :mod:`web.scene`); the aeroplane mesh is in body FRD and takes
``q_body_to_ned`` as its orientation. The mesh is the aircraft's own class (:mod:`web.aeroplane_mesh`:
light single or jet fighter) at its true size, picked by ``State.aircraft`` (the library key, as in
``RunInfo.aircraft``; State carries it, so a view that joins a running flight gets it too). An unknown
key is drawn as a generic light single, and the status line says so. Readouts show SI and the usual
display units (kt, ft, deg).

Cameras: every browser has its own camera-mode dropdown (a per-client GUI element): ``chase`` (behind
and above, level with the horizon), ``cockpit`` (the pilot's eye, looking along the body x axis, its up
the body's up: the view pitches, banks and yaws with the aircraft, so the horizon tilts by the bank
angle), ``orbit`` (the user drags the camera round the aircraft, which it follows) and ``free`` (the
viewer leaves the camera alone). Every camera update sends ``up_direction``, ``position`` and
``look_at`` together in one ``client.atomic()``, in that order. viser's browser camera is an orbit
control (camera-controls): it renders ``lookAt(target)`` with ``camera.up``, so the up sets the roll
exactly (the browser restores the eye after re-basing its orbit on the new up), while the eye and the
look-at point alone fix where it looks. The chase and orbit cameras keep the world's up; so does a
free camera chosen after the cockpit one. Measured in Chromium (tests/web/test_camera_modes_browser.py,
800×480 px, 75° field of view): a static 30° bank draws the horizon tilted 30.1°, a steady 50.7° turn
51.0°; 10° nose up puts it 297.9 px from the top (297.6 computed), the climbing turn 270.7–270.8 px at
the centre column (270.8 computed). (An earlier try noted a level horizon in a static bank and a view
pitched ~18° off in a turn; neither shows with this code and viser 1.1.1, whether the up goes before
or after the eye and look-at point, or the orientation goes as ``camera.wxyz`` after the eye.)

The motion platform (:mod:`web.platform_view`) appears beside the aircraft once platform messages
arrive: ``flightloop/<run>/platform_achieved`` (:class:`~simulator.messages.PlatformAchieved`, what a
platform driver's actuators do) while it is fresh, else ``flightloop/<run>/platform``
(:class:`~simulator.messages.PlatformCommand`, the sim's safety-limited command): base, top plate at the
reported pose, and six legs coloured by the stroke they use. ``flightloop/<run>/cueing``
(:class:`~simulator.messages.CueingState`) gives the readouts of the motion the pilot should feel
against what the platform gives.

Where the web server cannot listen (a port out of 0-65535 or in use, a host that is not this machine's
or does not resolve), :class:`Viewer` raises :class:`ViewServerError` before the node joins the run, so
``flightloop view`` ends at once with a one-line error and exit code 2 (viser itself would try the next
1000 ports, or hang for good, its server thread dead). Port 0 takes any free port.

Bad messages (anything that does not decode and validate as its topic's type, or carries an unusable
quaternion) are counted, shown, and dropped. If the sim stops the status line says for how long; a
sim that comes back (a new run under the same name, sim time restarting) clears the trail.
"""

from __future__ import annotations

import argparse
import collections
import math
import signal
import sys
import threading
import time
from dataclasses import dataclass, field
from typing import Any

import msgspec
import numpy as np
import viser
import zenoh

from cueing.platform import PlatformGeometry
from simulator import bus
from simulator.bus import ListenError, check_can_listen
from simulator.messages import CueingState, LoopStats, PlatformAchieved, PlatformCommand, State, decode
from simulator.runway import Runway
from web import backdrop, platform_view, scene
from web.aeroplane_mesh import AircraftMesh, Part, aircraft_mesh, surface_rotation
from web.cockpit import CockpitServer

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8080
DEFAULT_FPS = 30.0

KNOTS_PER_MPS = 3600.0 / 1852.0
FEET_PER_M = 1.0 / 0.3048

STALE_AFTER_S = 1.0
"""Wall time without a new State after which the status says "no data for N s"."""

ACHIEVED_FRESH_S = 0.5
"""Wall time a PlatformAchieved is preferred over the sim's PlatformCommand after it arrived."""

TRAIL_PERIOD_S = 0.25
"""Wall time between trail redraws (the trail is a whole new line-segments node each time)."""
TRAIL_SPACING_S = 0.2
"""Sim time between stored trail points."""
TRAIL_POINTS = 1500
"""Trail length, points (5 min of flight at TRAIL_SPACING_S)."""

READOUT_PERIOD_S = 0.1
"""Wall time between readout redraws."""

GROUND_SIZE_M = 20_000.0
CAMERA_FAR_M = 60_000.0
CAMERA_NEAR_M = 0.5
BACKDROP_STEP_M = 100.0
"""Horizontal distance the aircraft flies before the sky and ground disc are moved under it again."""

CHASE_LENGTH_M = 8.15
"""The chase camera keeps its distance for an aircraft up to this long, m; a longer one (the F-16) is
followed from further back, in proportion to its length."""

CAMERA_MODES = ("chase", "cockpit", "orbit", "free")
"""Camera modes of the per-browser dropdown (the first is the default)."""

SERVER_START_TIMEOUT_S = 10.0
"""Wall time the viser server gets to start listening (it takes ~0.05 s) before the viewer gives up."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the viewer's own options (--host, --port, --cockpit-port, --fps) to ``parser``."""
    parser.add_argument(
        "--host",
        default=DEFAULT_HOST,
        help=f"address the web server listens on (default {DEFAULT_HOST}: this machine only)",
    )
    parser.add_argument(
        "--port",
        type=_port,
        default=DEFAULT_PORT,
        help=f"web server port, 0-65535 (default {DEFAULT_PORT}; 0: any free port)",
    )
    parser.add_argument(
        "--cockpit-port",
        type=_port,
        default=None,
        help="port of the cockpit page, 0-65535 (PFD and pilot input; default: --port + 1)",
    )
    parser.add_argument(
        "--fps",
        type=_fps,
        default=DEFAULT_FPS,
        help=f"scene updates per second sent to browsers, 1..60 (default {DEFAULT_FPS:g})",
    )


def _port(text: str) -> int:
    """A TCP port option, 0-65535 (0: any free port)."""
    try:
        value = int(text)
    except ValueError:
        value = -1
    if not 0 <= value <= 65535:
        raise argparse.ArgumentTypeError(f"must be a port 0-65535, got {text!r}")
    return value


def _fps(text: str) -> float:
    """``--fps``: scene updates per second, 1..60."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not 1.0 <= value <= 60.0:
        raise argparse.ArgumentTypeError(f"must be 1..60 updates per second, got {text!r}")
    return value


class ViewServerError(ListenError):
    """The 3D view's web server cannot listen where it was asked to; the message says where and why."""


def check_can_serve(host: str, port: int) -> None:
    """Raise ViewServerError unless the 3D view's server can listen on ``host``:``port`` now
    (:func:`simulator.bus.check_can_listen`)."""
    try:
        check_can_listen(host, port, "the 3D view")
    except ListenError as error:
        raise ViewServerError(str(error)) from None


def start_view_server(host: str, port: int, timeout_s: float = SERVER_START_TIMEOUT_S) -> viser.ViserServer:
    """A viser server listening on ``host``:``port`` (0: any free port); ViewServerError if it cannot.

    Checks the address first (:func:`check_can_serve`), then starts viser on a helper thread and waits
    up to ``timeout_s`` (wall time, s) for it: viser never returns if its server thread dies. A port
    taken between the check and viser's bind (viser would quietly move to the next one) is an error too.
    """
    check_can_serve(host, port)
    outcome: dict[str, Any] = {}

    def start() -> None:
        try:
            outcome["server"] = viser.ViserServer(host=host, port=port, verbose=False)
        except Exception as error:  # reported below
            outcome["error"] = error

    starter = threading.Thread(target=start, name="viser-start", daemon=True)
    starter.start()
    starter.join(timeout_s)
    where = f"{host}:{port}"
    if starter.is_alive():
        raise ViewServerError(
            f"cannot serve the 3D view on {where}: the server did not start in {timeout_s:g} s"
        )
    if "error" in outcome:
        raise ViewServerError(f"cannot serve the 3D view on {where}: {outcome['error']}")
    server: viser.ViserServer = outcome["server"]
    if port != 0 and server.get_port() != port:
        server.stop()
        raise ViewServerError(f"cannot serve the 3D view on {where}: Address already in use")
    return server


@dataclass
class _BadMessages:
    """Messages that did not decode, per topic, and the last error."""

    counts: dict[str, int] = field(default_factory=lambda: collections.defaultdict(int))
    last: str = ""

    def add(self, topic: str, error: Exception) -> None:
        self.counts[topic] += 1
        self.last = f"{topic}: {error}"[:160]

    @property
    def total(self) -> int:
        return sum(self.counts.values())


def _state_problem(state: State) -> str | None:
    """Why a decoded State cannot be drawn, or None if it can."""
    try:
        scene.normalised_quaternion(state.q_body_to_ned)
        scene.scene_position(state.position_ned_m)
    except ValueError as error:
        return str(error)
    return None


def _fmt(value: float, spec: str) -> str:
    return format(value, spec) if math.isfinite(value) else "—"


def flight_readout(state: State) -> str:
    """Markdown table of a State's figures, in SI and display units."""
    roll, pitch, _ = (math.degrees(a) for a in state.euler_rad)
    heading = math.degrees(scene.heading_rad(state.q_body_to_ned)) % 360.0
    altitude = -state.position_ned_m[2]
    rows = [
        ("sim time", f"{state.t_ns / 1e9:.2f} s"),
        ("airspeed", f"{_fmt(state.tas_mps, '.1f')} m/s · {_fmt(state.tas_mps * KNOTS_PER_MPS, '.0f')} kt"),
        ("altitude", f"{_fmt(altitude, '.1f')} m · {_fmt(altitude * FEET_PER_M, '.0f')} ft"),
        ("roll", f"{_fmt(roll, '.1f')}°"),
        ("pitch", f"{_fmt(pitch, '.1f')}°"),
        ("heading", f"{_fmt(heading, '05.1f')}°"),
        ("alpha", f"{_fmt(math.degrees(state.alpha_rad), '.2f')}°"),
        ("beta", f"{_fmt(math.degrees(state.beta_rad), '.2f')}°"),
        ("Mach", f"{_fmt(state.mach, '.3f')}"),
        ("aircraft", state.aircraft or "—"),
    ]
    return _table(rows)


def loop_readout(stats: LoopStats | None) -> str:
    """Markdown table of the loop's figures (or a note that none arrived yet)."""
    if stats is None:
        return "loop: no statistics yet"
    rows = [
        ("loop rate", f"{stats.rate_hz:.0f} Hz ({stats.mode})"),
        ("step mean / max", f"{stats.step_mean_us:.0f} / {stats.step_max_us:.0f} µs"),
        ("lateness mean / max", f"{stats.lateness_mean_us:.0f} / {stats.lateness_max_us:.0f} µs"),
        ("overruns", f"{stats.overruns} (total {stats.overruns_total})"),
        ("slips", f"{stats.slips_total} ({stats.slipped_s_total:.2f} s lost)"),
        ("realtime factor", f"{stats.realtime_factor:.3f}"),
        ("rejected (sim)", f"{stats.rejected_messages_total}"),
    ]
    return _table(rows)


def _table(rows: list[tuple[str, str]]) -> str:
    lines = ["| | |", "|:--|--:|"]
    lines += [f"| {name} | {value} |" for name, value in rows]
    return "\n".join(lines)


class Viewer:
    """The viewer node: one bus session, one viser server, and the scene they drive.

    The server starts first (:func:`start_view_server`: ViewServerError, and the node never joins the
    run, if it cannot listen on ``host``:``port``). Call :meth:`serve` (blocks until ``stop`` is set) and
    then :meth:`close`.
    """

    def __init__(self, session: zenoh.Session, run: str, host: str, port: int, fps: float) -> None:
        self.server = start_view_server(host, port)
        self.run_name = run
        self.period_s = 1.0 / min(max(fps, 1.0), 60.0)
        self._session = session
        self._state_sub = session.declare_subscriber(bus.key(run, "state"), zenoh.handlers.RingChannel(1))
        self._loop_sub = session.declare_subscriber(bus.key(run, "loop"), zenoh.handlers.RingChannel(1))
        self._platform_subs = {
            topic: session.declare_subscriber(bus.key(run, topic), zenoh.handlers.RingChannel(1))
            for topic in ("platform", "platform_achieved", "cueing")
        }
        self._token = bus.announce(session, run, "viewer")

        self.server.gui.set_panel_label(f"flightloop · {run}")
        self._build_scene()
        self._build_gui()

        self.state: State | None = None
        self.loop_stats: LoopStats | None = None
        self.platform_command: PlatformCommand | None = None
        self.platform_achieved: PlatformAchieved | None = None
        self.cueing_state: CueingState | None = None
        self._achieved_wall = -math.inf
        self._platform_dirty = False
        self._platform_name: str | None = None
        self.platform_geometry: PlatformGeometry | None = None
        self.platform_note: str | None = None
        self.bad = _BadMessages()
        self.states_seen = 0
        self.restarts = 0
        self._last_state_wall: float | None = None
        self._trail: collections.deque[tuple[float, float, float]] = collections.deque(maxlen=TRAIL_POINTS)
        self._trail_last_t_ns = -(10**18)
        self._trail_dirty = False
        self._next_trail_draw = 0.0
        self._next_readout = 0.0
        self._pose_dirty = False
        self._new_clients: set[int] = set()
        self._tick_times: collections.deque[float] = collections.deque(maxlen=120)
        self.server.on_client_connect(self._on_client_connect)
        self.server.on_client_disconnect(self._on_client_disconnect)

    # -- scene and GUI ------------------------------------------------------------------------

    def _build_scene(self) -> None:
        s = self.server.scene
        s.set_up_direction(scene.UP_DIRECTION)
        s.add_grid(
            "/ground",
            width=GROUND_SIZE_M,
            height=GROUND_SIZE_M,
            plane="xy",
            cell_size=50.0,
            section_size=500.0,
            cell_color=(150, 170, 140),
            section_color=(90, 110, 85),
            plane_color=(205, 220, 190),
            plane_opacity=1.0,
            fade_distance=GROUND_SIZE_M,
            fade_from="camera",
            shadow_opacity=0.0,
        )
        # The run's runway (simulator.runway.Runway's defaults: the one the sim's ILS approach flies; the
        # bus does not carry a run's runway yet), just above the ground to avoid z-fighting.
        runway = Runway()
        along = np.array([math.cos(runway.heading_rad), math.sin(runway.heading_rad), 0.0])
        s.add_box(
            "/runway",
            dimensions=(runway.length_m, runway.width_m, 0.05),
            color=(70, 70, 75),
            position=np.asarray(runway.threshold_ned_m) + 0.5 * runway.length_m * along + (0.0, 0.0, -0.05),
            wxyz=scene.quaternion_from_euler(0.0, 0.0, runway.heading_rad),
            cast_shadow=False,
        )
        self.backdrop = s.add_frame("/backdrop", show_axes=False)
        self._backdrop_at = np.zeros(2)
        for part in backdrop.sky():
            s.add_mesh_trimesh(
                f"/backdrop/{part.name}", backdrop.unlit_mesh(part), cast_shadow=False, receive_shadow=False
            )
        ground = backdrop.ground()
        s.add_mesh_simple(
            f"/backdrop/{ground.name}",
            vertices=ground.vertices,
            faces=ground.faces,
            color=ground.color,
            side="double",
            cast_shadow=False,
            receive_shadow=False,
            position=(0.0, 0.0, 1.0),  # 1 m below the grid, so the grid is drawn over it
        )
        self.aircraft_key: str | None = None
        self.aircraft_note: str | None = None
        self.aircraft: Any = None
        self._build_aircraft(aircraft_mesh(None)[0])
        self._trail_handle: Any = None
        initial = self.server.initial_camera
        initial.up = scene.UP_VECTOR
        initial.far = CAMERA_FAR_M
        initial.near = CAMERA_NEAR_M
        initial.position = (-60.0, -40.0, -40.0)
        initial.look_at = (0.0, 0.0, 0.0)

    def _build_aircraft(self, mesh: AircraftMesh) -> None:
        """(Re)build the aeroplane: a frame of fixed parts and a hinge frame per control surface."""
        s = self.server.scene
        if self.aircraft is not None:
            self.aircraft.remove()  # the new mesh's parts need not have the old one's names
        self.aircraft_mesh = mesh
        self.aircraft_span_m = mesh.span_m
        self.aircraft = s.add_frame("/aircraft", show_axes=False, visible=False)
        self._surfaces: list[tuple[Part, Any]] = []
        self._deflections_rad: dict[int, float] = {}
        for part in mesh.parts:
            path, vertices = f"/aircraft/{part.name}", part.vertices
            if part.hinge is not None:
                hinge_frame = s.add_frame(
                    f"/aircraft/{part.name}", show_axes=False, position=part.hinge.origin_m
                )
                self._surfaces.append((part, hinge_frame))
                path, vertices = f"{path}/mesh", vertices - np.asarray(part.hinge.origin_m, dtype=np.float32)
            s.add_mesh_simple(
                path, vertices=vertices, faces=part.faces, color=part.color, flat_shading=True, side="double"
            )

    def _build_platform(self, name: str) -> None:
        """(Re)build the motion platform ``name`` (a preset of :mod:`cueing.platform`), hidden until drawn."""
        self._platform_name = name
        try:
            self.platform_geometry = platform_view.geometry(name)
        except ValueError as error:
            self.platform_note = f"motion platform not drawn: {error}"
            self.platform_geometry = None
            return
        self.platform_note = None
        s = self.server.scene
        g = self.platform_geometry
        self.platform = s.add_frame("/platform", show_axes=False, visible=False)
        self.platform_top = s.add_frame("/platform/top", show_axes=False)
        for path, part in (
            ("/platform/base", platform_view.base_plate(g)),
            ("/platform/top/plate", platform_view.top_plate(g)),
        ):
            s.add_mesh_simple(
                path, vertices=part.vertices, faces=part.faces, color=part.color, flat_shading=True
            )
        self.platform_legs = s.add_line_segments(
            "/platform/legs",
            points=platform_view.leg_segments(g, np.zeros(6)),
            colors=np.repeat(platform_view.stroke_colours(np.zeros(6))[:, None, :], 2, axis=1),
            thickness=platform_view.LEG_THICKNESS_M,
            thickness_units="world",
        )

    def _build_gui(self) -> None:
        g = self.server.gui
        self.status_md = g.add_markdown(f"**waiting for sim on {self.run_name}**")
        self._camera_modes: dict[int, Any] = {}
        self._applied_modes: dict[int, str] = {}
        self.show_trail = g.add_checkbox("flight path", initial_value=True)
        with g.add_folder("flight"):
            self.flight_md = g.add_markdown("no state yet")
        with g.add_folder("loop"):
            self.loop_md = g.add_markdown(loop_readout(None))
        with g.add_folder("motion platform"):
            self.platform_md = g.add_markdown("no platform messages")
        with g.add_folder("viewer", expand_by_default=False):
            self.viewer_md = g.add_markdown("")
        self.show_trail.on_update(lambda _: self._on_trail_toggle())

    def _on_trail_toggle(self) -> None:
        if self._trail_handle is not None:
            self._trail_handle.visible = self.show_trail.value

    def _on_client_connect(self, client: viser.ClientHandle) -> None:
        # Runs in viser's thread pool; the main loop sets the camera once the client reported it.
        self._camera_modes[client.client_id] = client.gui.add_dropdown(
            "camera", CAMERA_MODES, initial_value=CAMERA_MODES[0], order=-1.0
        )
        self._new_clients.add(client.client_id)

    def _on_client_disconnect(self, client: viser.ClientHandle) -> None:
        self._camera_modes.pop(client.client_id, None)
        self._applied_modes.pop(client.client_id, None)

    def camera_mode(self, client_id: int) -> str:
        """The camera mode a browser chose (``chase`` until its dropdown exists)."""
        handle = self._camera_modes.get(client_id)
        return CAMERA_MODES[0] if handle is None else str(handle.value)

    # -- the loop -----------------------------------------------------------------------------

    def serve(self, stop: threading.Event) -> None:
        """Run the paced update loop until ``stop`` is set (deadline-based, never catches up)."""
        deadline = time.monotonic()
        while not stop.is_set():
            self.tick(time.monotonic())
            deadline += self.period_s
            now = time.monotonic()
            if deadline < now:
                deadline = now
            stop.wait(deadline - now)

    def tick(self, now: float) -> None:
        """One update: take the latest samples, then redraw what changed."""
        self._tick_times.append(now)
        self._take_state(now)
        self._take_loop_stats()
        self._take_platform(now)
        with self.server.atomic():
            if self._pose_dirty and self.state is not None:
                self._draw_pose(self.state)
            if (self._platform_dirty or self._pose_dirty) and self.state is not None:
                self._draw_platform(now, self.state)
            self._drive_cameras()
        if self._trail_dirty and now >= self._next_trail_draw:
            self._draw_trail()
            self._next_trail_draw = now + TRAIL_PERIOD_S
        if now >= self._next_readout:
            self._draw_readouts(now)
            self._next_readout = now + READOUT_PERIOD_S
        self._pose_dirty = False

    def _take_state(self, now: float) -> None:
        sample = self._state_sub.try_recv()
        if sample is None:
            return
        try:
            state = decode(sample.payload.to_bytes(), State)
        except (msgspec.ValidationError, msgspec.DecodeError) as error:
            self.bad.add("state", error)
            return
        problem = _state_problem(state)
        if problem is not None:
            self.bad.add("state", ValueError(problem))
            return
        if state.aircraft != self.aircraft_key:
            self.aircraft_key = state.aircraft
            mesh, self.aircraft_note = aircraft_mesh(state.aircraft)
            self._build_aircraft(mesh)
        previous = self.state
        if previous is not None and (state.t_ns < previous.t_ns or state.seq < previous.seq):
            # The sim restarted (or a new one took the run name): start a new flight path.
            self.restarts += 1
            self._trail.clear()
            self._trail_last_t_ns = -(10**18)
        self.state = state
        self.states_seen += 1
        self._last_state_wall = now
        self._pose_dirty = True
        if state.t_ns - self._trail_last_t_ns >= TRAIL_SPACING_S * 1e9:
            self._trail.append(state.position_ned_m)
            self._trail_last_t_ns = state.t_ns
            self._trail_dirty = True

    def _take_loop_stats(self) -> None:
        sample = self._loop_sub.try_recv()
        if sample is None:
            return
        try:
            self.loop_stats = decode(sample.payload.to_bytes(), LoopStats)
        except (msgspec.ValidationError, msgspec.DecodeError) as error:
            self.bad.add("loop", error)

    def _take_platform(self, now: float) -> None:
        """The latest platform command, achieved pose and cueing state, each validated like a State."""
        for topic, message_type in (
            ("platform", PlatformCommand),
            ("platform_achieved", PlatformAchieved),
            ("cueing", CueingState),
        ):
            sample = self._platform_subs[topic].try_recv()
            if sample is None:
                continue
            try:
                message = decode(sample.payload.to_bytes(), message_type)
            except (msgspec.ValidationError, msgspec.DecodeError) as error:
                self.bad.add(topic, error)
                continue
            if topic == "platform":
                self.platform_command = message
            elif topic == "platform_achieved":
                self.platform_achieved = message
                self._achieved_wall = now
            else:
                self.cueing_state = message
            self._platform_dirty = self._platform_dirty or topic != "cueing"

    def platform_pose(self, now: float) -> PlatformCommand | PlatformAchieved | None:
        """The platform message drawn: the driver's achieved pose while fresh, else the sim's command."""
        if self.platform_achieved is not None and now - self._achieved_wall <= ACHIEVED_FRESH_S:
            return self.platform_achieved
        return self.platform_command

    def _draw_platform(self, now: float, state: State) -> None:
        message = self.platform_pose(now)
        self._platform_dirty = False
        if message is None:
            return
        if message.platform != self._platform_name:
            self._build_platform(message.platform)
        if self.platform_geometry is None:
            return
        where = platform_view.placement(state.position_ned_m, state.q_body_to_ned, self.aircraft_span_m)
        self.platform.position = where.position_m
        self.platform.wxyz = where.wxyz
        pose = np.array([*message.position_m, *message.euler_rad])
        self.platform_top.position = platform_view.top_position(pose)
        self.platform_top.wxyz = scene.quaternion_from_euler(*pose[3:])
        used = platform_view.stroke_used(self.platform_geometry, message.leg_lengths_m)
        self.platform_legs.points = platform_view.leg_segments(self.platform_geometry, pose)
        self.platform_legs.colors = np.repeat(platform_view.stroke_colours(used)[:, None, :], 2, axis=1)
        if not self.platform.visible:
            self.platform.visible = True

    def _draw_pose(self, state: State) -> None:
        position = scene.scene_position(state.position_ned_m)
        self.aircraft.position = position
        self.aircraft.wxyz = scene.normalised_quaternion(state.q_body_to_ned)
        for index, (part, hinge_frame) in enumerate(self._surfaces):
            assert part.hinge is not None
            deflection_rad = getattr(state.controls, part.hinge.control)
            if math.isfinite(deflection_rad) and deflection_rad != self._deflections_rad.get(index):
                hinge_frame.wxyz = surface_rotation(part.hinge, deflection_rad)  # only when it moved
                self._deflections_rad[index] = deflection_rad
        if not self.aircraft.visible:
            self.aircraft.visible = True
        if np.hypot(*(position[:2] - self._backdrop_at)) > BACKDROP_STEP_M:
            self._backdrop_at = position[:2].copy()
            self.backdrop.position = (position[0], position[1], 0.0)

    def _drive_cameras(self) -> None:
        state = self.state
        mesh = self.aircraft_mesh
        chase_scale = max(1.0, mesh.length_m / CHASE_LENGTH_M)
        for client_id, client in self.server.get_clients().items():
            camera = client.camera
            if camera.update_timestamp == 0.0:
                continue  # the browser has not reported its camera yet
            mode = self.camera_mode(client_id)
            entering = self._applied_modes.get(client_id) != mode
            if client_id in self._new_clients or entering:
                self._new_clients.discard(client_id)
                camera.far = CAMERA_FAR_M
                camera.near = CAMERA_NEAR_M
                if mode == "free":
                    camera.up_direction = scene.UP_VECTOR  # a free camera left from the cockpit is upright
            if state is None or mode == "free" or not (self._pose_dirty or entering):
                self._applied_modes[client_id] = mode
                continue
            self._applied_modes[client_id] = mode
            up: tuple[float, float, float] | np.ndarray = scene.UP_VECTOR
            if mode == "cockpit":
                eye, target, up = scene.cockpit_camera(
                    state.position_ned_m, state.q_body_to_ned, mesh.pilot_eye_m
                )
            elif mode == "orbit" and not entering:
                eye, target = scene.orbit_camera(state.position_ned_m, camera.position, camera.look_at)
            else:  # chase, and where an orbit starts
                eye, target = scene.chase_camera(state.position_ned_m, state.q_body_to_ned, scale=chase_scale)
            with client.atomic():  # the browser applies the three together, in this order
                camera.up_direction = up
                camera.position = eye
                camera.look_at = target

    def _draw_trail(self) -> None:
        self._trail_dirty = False
        points = list(self._trail)
        if self.state is not None:
            points.append(self.state.position_ned_m)
        if len(points) < 2:
            return
        p = np.asarray(points, dtype=np.float32)
        segments = np.stack([p[:-1], p[1:]], axis=1)
        self._trail_handle = self.server.scene.add_line_segments(
            "/trail",
            points=segments,
            colors=(230, 120, 20),
            thickness=2.5,
            thickness_units="screen",
            visible=self.show_trail.value,
        )

    def _draw_readouts(self, now: float) -> None:
        if self.state is None or self._last_state_wall is None:
            status = f"**waiting for sim on {self.run_name}**"
        else:
            age = now - self._last_state_wall
            if age > STALE_AFTER_S:
                status = f"**no data for {age:.0f} s** on {self.run_name}"
            else:
                status = f"**live** · run {self.run_name}"
        if self.aircraft_note:
            status += f"  \n{self.aircraft_note}"
        if self.bad.total:
            status += f"  \nbad messages: {self.bad.total} (last: {self.bad.last})"
        self._set_md(self.status_md, status)
        if self.state is not None:
            self._set_md(self.flight_md, flight_readout(self.state))
        self._set_md(self.loop_md, loop_readout(self.loop_stats))
        self._set_md(self.platform_md, self.platform_readout(now))
        self._set_md(
            self.viewer_md,
            _table(
                [
                    ("view rate", f"{self.update_rate_hz():.1f} Hz"),
                    ("states drawn", f"{self.states_seen}"),
                    ("sim restarts", f"{self.restarts}"),
                    ("browsers", f"{len(self.server.get_clients())}"),
                    ("cameras", " ".join(sorted(self.camera_mode(c) for c in self.server.get_clients()))),
                ]
            ),
        )

    def platform_readout(self, now: float) -> str:
        """Markdown of the platform drawn (source, pose, stroke per leg) and of the cueing state."""
        message = self.platform_pose(now)
        if message is None:
            return self.platform_note or "no platform messages"
        if isinstance(message, PlatformAchieved):
            source = f"achieved ({'simulated servos' if message.simulated else 'hardware'}, {message.mode})"
        else:
            source = f"commanded ({message.algorithm}, {message.mode}, {message.limit_hits_total} limit hits)"
        rows = [("platform", message.platform), ("drawn", source)]
        if self.platform_geometry is not None:
            used = platform_view.stroke_used(self.platform_geometry, message.leg_lengths_m)
            rows.append(("stroke used", " ".join(f"{100 * u:.0f}%" for u in used)))
            segments = np.asarray(self.platform_legs.points, dtype=np.float64)  # what the scene holds
            drawn = np.linalg.norm(segments[:, 1] - segments[:, 0], axis=1) / platform_view.DISPLAY_SCALE
            rows.append(("legs drawn", " ".join(f"{length:.3f}" for length in drawn) + " m"))
        x, y, z = (100.0 * c for c in message.position_m)
        roll, pitch, yaw = (math.degrees(a) for a in message.euler_rad)
        rows.append(("surge sway heave", f"{x:.1f} {y:.1f} {z:.1f} cm"))
        rows.append(("roll pitch yaw", f"{roll:.2f} {pitch:.2f} {yaw:.2f}°"))
        cue = self.cueing_state
        if cue is not None:
            pilot = " ".join(f"{c:.2f}" for c in cue.specific_force_head_body_mps2)
            felt = " ".join(f"{c:.2f}" for c in cue.platform_specific_force_mps2)
            rows.append(("f pilot / platform", f"{pilot} / {felt} m/s²"))
        if self.platform_note:
            rows.append(("note", self.platform_note))
        return _table(rows)

    @staticmethod
    def _set_md(handle: Any, content: str) -> None:
        if handle.content != content:
            handle.content = content

    def update_rate_hz(self) -> float:
        """Updates per second over the last ~120 ticks."""
        if len(self._tick_times) < 2:
            return 0.0
        span = self._tick_times[-1] - self._tick_times[0]
        return (len(self._tick_times) - 1) / span if span > 0 else 0.0

    def close(self) -> None:
        """Stop the web server and leave the bus (undeclare token and subscribers)."""
        try:
            self.server.stop()
        finally:
            for entity in (self._token, self._state_sub, self._loop_sub, *self._platform_subs.values()):
                try:
                    entity.undeclare()
                except zenoh.ZError:
                    pass


def run(args: argparse.Namespace) -> int:
    """Run the viewer node until SIGINT or SIGTERM; returns the process exit code.

    ``args`` carries ``bus`` (endpoint), ``run`` (run name) and this module's options. Raises
    ViewServerError (an OSError: the CLI's one-line error, exit code 2) if the 3D view cannot listen.
    """
    try:
        bus.check_run_name(args.run)
        session = bus.open_session(args.bus)
    except bus.BusError as error:
        print(f"viewer: {error}", file=sys.stderr, flush=True)
        return 2
    stop = threading.Event()
    previous_handlers: dict[int, Any] = {}
    if threading.current_thread() is threading.main_thread():
        for signum in (signal.SIGINT, signal.SIGTERM):
            previous_handlers[signum] = signal.signal(signum, lambda *_: stop.set())
    viewer = cockpit = None
    try:
        viewer = Viewer(session, args.run, args.host, args.port, getattr(args, "fps", DEFAULT_FPS))
        view_url = f"http://{args.host}:{viewer.server.get_port()}"
        print(f"viewer: {view_url}", flush=True)
        cockpit_port = getattr(args, "cockpit_port", None)
        cockpit_port = viewer.server.get_port() + 1 if cockpit_port is None else cockpit_port
        cockpit = CockpitServer(session, args.run, args.host, cockpit_port, view_url)
        try:
            cockpit.start()
        except OSError as error:
            print(f"viewer: {error}", file=sys.stderr, flush=True)
            return 2
        print(f"cockpit: {cockpit.url}", flush=True)
        viewer.serve(stop)
    finally:
        if cockpit is not None:
            cockpit.close()
        if viewer is not None:
            viewer.close()
        session.close()
        for signum, handler in previous_handlers.items():
            signal.signal(signum, handler)
    print("viewer: stopped", flush=True)
    return 0
