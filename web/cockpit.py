"""The cockpit page: primary flight display and pilot input in the browser, over one WebSocket.

A small HTTP + WebSocket server (the ``websockets`` library, which viser already depends on) that runs
beside the viser 3D view in the viewer process, on its own port and its own thread:

* ``GET /`` serves ``web/assets/cockpit.html`` (PFD drawn on a canvas, readouts, the 3D view in a frame,
  keyboard and Gamepad-API input); ``GET /config.json`` tells the page its run and the 3D view's URL.
  Every response says ``Origin-Agent-Cluster: ?1``: the page then keeps to its own origin's renderer
  process, so the 3D view's frame (viser, same host, another port: the same *site*, which Chromium would
  otherwise put in the page's process) runs in a process of its own. Rendered in software, the view's
  long frames used to hold up the page's main thread, its key events and its input timer
  (``bench/bench_cockpit.py --view on``, paired runs on 2 cores: at load 3–7, key press to sim p95
  366/648 ms without, 188/316 ms with, its key-handling stage p95 349/631 → 51/109 ms, as with the view
  off; at load 6–16, 670/1541/1833 → 582/455/305 ms). What is left is the machine's load: the cockpit
  server alone, probed without the page, then has a p95 of 5–400 ms. The page redraws its display when
  something it shows has arrived (at ``push_hz``), not on every animation frame: at 60 Hz, drawing
  unchanged frames takes CPU from its 50 Hz input timer (view on, quiet machine, paired runs: 48 Hz sent,
  display 59 Hz, key press to sim median 40 ms before; 50 Hz, 32–34 Hz, 36 ms after; one earlier run with
  another process loading both cores sent 22 Hz; view off after: 50 Hz, 30–31 Hz, median 24.5 ms).
* ``/ws`` pushes the latest ``state``, ``loop`` and ``events`` messages of the run (the bus bytes,
  unchanged) to each page at ``push_hz``, latest sample only, so a slow or stalled browser only slows
  its own socket.
* ``GET /aircraft.json?key=KEY`` tells the page what it needs of the aircraft the State names (its
  flap lever's settings, :func:`aircraft_json`).
* The page sends the devices' **raw** axes, ``{"raw": {"t_ns", "seq", "pitch", "roll", "pedal",
  "throttle", "brake", "flaps_deg", "source"}}`` (:class:`RawInput`); this server shapes them with the
  pilot's input mapping
  (:class:`InputMapping`: dead zone, expo and trim per axis, :mod:`pilot_models.input_mapping`) into a
  :class:`~simulator.messages.PilotInput` and publishes it on ``flightloop/<run>/pilot``. The page's
  trim buttons send ``{"trim": {"axis", "direction"}}``, its settings ``{"mapping": {"axis",
  "dead_zone", "expo"}}``; every page is sent the mapping (``{"topic": "mapping"}``) when it connects and
  whenever it changes, and the last PilotInput published (``{"topic": "pilot"}``), so what the sim is
  sent stays visible. A frame that is already a PilotInput is validated and published byte for byte
  (for other pilots' tools). A bad frame is refused with ``{"topic": "error", ...}`` naming the field,
  and counted.
* A frame ``{"command": name, "request": {...} | null, "id": n}`` is a run-control command
  (:data:`~simulator.messages.COMMANDS`: pause, resume, status, reset, cueing, autopilot, ...; seek,
  speed for a replay). It is
  sent with :func:`simulator.bus.send_command` from a worker thread (a slow or absent node never holds
  up the event loop), and the answer comes back as ``{"topic": "reply", "msg": {"id", "command", "ok",
  "error", ...the CommandReply's fields}}``; an unknown command, a bad request or no node answering is
  an ``ok: false`` reply whose ``error`` says so.

Listens on loopback unless told otherwise, like every flightloop server. ``web`` imports the plain
numerical library ``pilot_models`` for the mapping (one implementation of dead zone, expo and trim for
every input path), beside ``simulator``.
"""

from __future__ import annotations

import asyncio
import dataclasses
import functools
import json
import math
import threading
from collections.abc import Callable
from http import HTTPStatus
from importlib import resources
from typing import Annotated, Literal

import msgspec
import zenoh
from websockets.asyncio.server import ServerConnection, serve
from websockets.datastructures import Headers
from websockets.exceptions import ConnectionClosed
from websockets.http11 import Request, Response

from pilot_models.input_mapping import AxisMapping, axis_to_control, trim_button
from simulator import bus, messages
from simulator.aircraft import load_aircraft
from simulator.flaps import flaps_of
from simulator.messages import COMMANDS, CommandReply, Normalised, PilotInput, UnitInterval

PUSH_HZ = 30.0
"""How often the page gets the latest state, Hz (the sim may run at 2 kHz; a display needs ~30 Hz)."""

PUSHED_TOPICS = ("state", "loop", "events", "autopilot", "cueing")
"""The run's topics each page is sent (latest sample only): the PFD's, the autopilot's modes and targets,
and the cueing state (which algorithm drives the platform)."""

COMMAND_TIMEOUT_S = 2.0
"""How long a run-control command waits for a node's answer before the page is told nobody answered."""
SLOW_COMMANDS_TIMEOUT_S = {"autopilot": 30.0, "load": 30.0}
"""Commands that may take longer: the sim designs the autopilot's law on the first ``autopilot`` command
and on every ``load`` (a second or two; more on a loaded machine)."""

_ASSETS = {
    "/": ("cockpit.html", "text/html; charset=utf-8"),
    "/cockpit.js": ("cockpit.js", "text/javascript; charset=utf-8"),
}


def _asset(name: str) -> bytes:
    return resources.files("web").joinpath("assets", name).read_bytes()


class CommandFrame(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """A run-control command from the page (page protocol, not a bus message)."""

    command: str
    request: dict[str, object] | None = None
    id: int = 0


class RawInput(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """The page's devices as read, before the mapping (page protocol): axes in [−1, 1] with the signs of
    :class:`~simulator.messages.PilotInput` (+ is aft stick, right stick, right pedal); ``throttle`` the
    absolute lever (None: keep the trim throttle); ``t_ns`` the page's clock, ns."""

    t_ns: Annotated[int, msgspec.Meta(ge=0)]
    seq: Annotated[int, msgspec.Meta(ge=0)]
    pitch: Normalised = 0.0
    roll: Normalised = 0.0
    pedal: Normalised = 0.0
    throttle: UnitInterval | None = None
    source: Annotated[str, msgspec.Meta(max_length=64)] = "browser"
    brake: UnitInterval = 0.0
    """Wheel brakes, 0..1 (passed on as they are)."""
    flaps_deg: Annotated[float, msgspec.Meta(ge=0.0, le=90.0)] | None = None
    """The flap lever, deg of flap (passed on as it is; None: the page has not moved it)."""


Axis = Literal["pitch", "roll", "pedal"]
AXES: tuple[Axis, ...] = ("pitch", "roll", "pedal")
"""The mapped axes, and the PilotInput field each becomes (below)."""
_FIELD = {"pitch": "stick_pitch", "roll": "stick_roll", "pedal": "pedal"}


class TrimPress(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """One press of a trim button: +1 trims the axis positive (pitch: nose up), −1 negative."""

    axis: Axis
    direction: Literal[-1, 1]


class MappingChange(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """New dead zone and/or expo of one axis (fractions of full deflection; None: unchanged)."""

    axis: Axis
    dead_zone: float | None = None
    expo: float | None = None


class InputMapping:
    """The browser pilot's mapping: an :class:`~pilot_models.input_mapping.AxisMapping` and a trim per
    axis (dimensionless, fractions of full deflection). Shared by every page of this cockpit: it is
    the pilot's, not the browser tab's. Used from the server's event loop only."""

    def __init__(self) -> None:
        self.axes: dict[str, AxisMapping] = {axis: AxisMapping() for axis in AXES}
        self.trims: dict[str, float] = {axis: 0.0 for axis in AXES}

    def pilot_input(self, raw: RawInput) -> PilotInput:
        """The PilotInput the sim is sent for these raw axes: dead zone, expo, then + trim, clipped."""
        controls = {
            _FIELD[axis]: axis_to_control(self.axes[axis], getattr(raw, axis), self.trims[axis])
            for axis in AXES
        }
        return PilotInput(
            t_ns=raw.t_ns, seq=raw.seq, throttle=raw.throttle, source=raw.source, brake=raw.brake,
            flaps_deg=raw.flaps_deg, **controls,
        )  # fmt: skip

    def trim(self, press: TrimPress) -> None:
        """Move an axis's trim by its ``trim_step``, within its ``trim_limit``."""
        self.trims[press.axis] = trim_button(self.axes[press.axis], self.trims[press.axis], press.direction)

    def change(self, change: MappingChange) -> None:
        """Set an axis's dead zone / expo; ValueError naming the field and its range if out of it."""
        fields = {
            name: getattr(change, name) for name in ("dead_zone", "expo") if getattr(change, name) is not None
        }
        self.axes[change.axis] = dataclasses.replace(self.axes[change.axis], **fields)

    def describe(self) -> dict[str, dict[str, float]]:
        """Per axis: dead zone, expo, trim, trim step and limit (what the page shows)."""
        return {
            axis: {
                "dead_zone": m.dead_zone,
                "expo": m.expo,
                "trim": self.trims[axis],
                "trim_step": m.trim_step,
                "trim_limit": m.trim_limit,
            }
            for axis, m in self.axes.items()
        }


class _FrameKind(msgspec.Struct):
    """Just enough of a page frame to tell what it is (a command, raw axes, a trim press, a mapping
    change; none of them: a PilotInput)."""

    command: object = None
    raw: object = None
    trim: object = None
    mapping: object = None


class _RawFrame(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    raw: RawInput


class _TrimFrame(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    trim: TrimPress


class _MappingFrame(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    mapping: MappingChange


_frame_kind = msgspec.json.Decoder(_FrameKind)


def run_command(session: zenoh.Session, run: str, frame: CommandFrame, timeout_s: float) -> dict[str, object]:
    """Send one page command on the bus and return the page's reply (blocking; call from a worker).

    Every failure (unknown command, request that does not validate, no node answering) is an
    ``ok: false`` reply naming the command and the problem, never an exception. Fields the node left
    out (None) are left out of the reply; nested messages (``autopilot``) become plain JSON objects.
    """
    head: dict[str, object] = {"id": frame.id, "command": frame.command}
    try:
        if frame.command not in COMMANDS:
            raise bus.BusError(f"unknown command {frame.command!r}; commands: {', '.join(COMMANDS)}")
        request_type = COMMANDS[frame.command]
        if request_type is None and frame.request:
            raise ValueError(f"{frame.command} takes no request, got {frame.request!r}")
        request = None if request_type is None else msgspec.convert(frame.request or {}, request_type)
        reply = bus.send_command(session, run, frame.command, request, timeout_s=timeout_s)
    except (bus.BusError, msgspec.ValidationError, ValueError) as error:
        reply = CommandReply(ok=False, error=f"{frame.command}: {error}")
    return {**head, **msgspec.to_builtins(reply)}  # nested messages too (an autopilot status); no Nones


@functools.lru_cache(maxsize=16)
def aircraft_json(key: str) -> bytes:
    """``GET /aircraft.json?key=KEY``: what the page needs of a library aircraft (the State names its
    key): its name and flap lever settings (deg; empty without flaps). KeyError, ValueError or OSError
    for a key that is not one."""
    model = load_aircraft(key)
    flaps = flaps_of(model)
    settings = [] if flaps is None else [round(math.degrees(d), 9) for d in flaps.deflection_rad]
    return json.dumps({"key": model.key, "name": model.name, "flap_settings_deg": settings}).encode()


def envelope(topic: str, payload: bytes) -> str:
    """The WebSocket frame for a bus message: ``{"topic": ..., "msg": <the message's JSON>}``."""
    return f'{{"topic":"{topic}","msg":{payload.decode()}}}'


class CockpitServer:
    """Serves the cockpit page of one run; start with :meth:`start`, stop with :meth:`close`."""

    def __init__(
        self,
        session: zenoh.Session,
        run: str,
        host: str,
        port: int,
        view_url: str,
        push_hz: float = PUSH_HZ,
        command_timeout_s: float = COMMAND_TIMEOUT_S,
    ) -> None:
        self.run = run
        self.command_timeout_s = command_timeout_s
        self.commands_sent = 0
        self._session = session
        self.host = host
        self.port = port
        self.view_url = view_url
        self.period_s = 1.0 / push_hz
        self.inputs_published = 0
        self.inputs_refused = 0
        self.mapping = InputMapping()
        self.clients = 0
        self._latest: dict[str, bytes] = {"mapping": json.dumps(self.mapping.describe()).encode()}
        self._subscribers = [
            session.declare_subscriber(bus.key(run, topic), self._keep_latest(topic))
            for topic in PUSHED_TOPICS
        ]
        self._pilot = session.declare_publisher(bus.key(run, "pilot"))
        self._loop = asyncio.new_event_loop()
        self._ready = threading.Event()
        self._stopped: asyncio.Event | None = None
        self._thread = threading.Thread(target=self._serve_forever, name="cockpit", daemon=True)
        self._error: BaseException | None = None

    def _keep_latest(self, topic: str) -> Callable[[zenoh.Sample], None]:
        def on_sample(sample: zenoh.Sample) -> None:
            self._latest[topic] = sample.payload.to_bytes()

        return on_sample

    # -- HTTP ----------------------------------------------------------------------------------

    def _http(self, connection: ServerConnection, request: Request) -> Response | None:
        path = request.path.split("?", 1)[0]
        if path == "/ws":
            return None  # the WebSocket handshake goes on
        if path == "/config.json":
            body = json.dumps({"run": self.run, "view_url": self.view_url}).encode()
            return _response(HTTPStatus.OK, "application/json", body)
        if path == "/aircraft.json":
            key = request.path.partition("?key=")[2]
            try:
                return _response(HTTPStatus.OK, "application/json", aircraft_json(key))
            except (KeyError, ValueError, OSError) as error:
                body = json.dumps({"error": f"aircraft {key!r}: {error}"}).encode()
                return _response(HTTPStatus.NOT_FOUND, "application/json", body)
        if path in _ASSETS:
            name, content_type = _ASSETS[path]
            return _response(HTTPStatus.OK, content_type, _asset(name))
        return _response(
            HTTPStatus.NOT_FOUND, "text/plain; charset=utf-8", f"no such page: {path}\n".encode()
        )

    # -- WebSocket -----------------------------------------------------------------------------

    async def _push(self, connection: ServerConnection) -> None:
        sent: dict[str, bytes] = {}
        while True:
            for topic, payload in list(self._latest.items()):
                if sent.get(topic) is not payload:
                    await connection.send(envelope(topic, payload))
                    sent[topic] = payload
            await asyncio.sleep(self.period_s)

    async def _command(self, connection: ServerConnection, data: bytes) -> None:
        try:
            frame = msgspec.json.decode(data, type=CommandFrame)
        except msgspec.ValidationError as error:
            reply: dict[str, object] = {"ok": False, "command": None, "error": f"command refused: {error}"}
        else:
            self.commands_sent += 1
            timeout_s = max(self.command_timeout_s, SLOW_COMMANDS_TIMEOUT_S.get(frame.command, 0.0))
            reply = await asyncio.get_running_loop().run_in_executor(
                None, run_command, self._session, self.run, frame, timeout_s
            )
        try:
            await connection.send(json.dumps({"topic": "reply", "msg": reply}))
        except ConnectionClosed:
            pass

    async def _receive(self, connection: ServerConnection) -> None:
        pending: set[asyncio.Task[None]] = set()
        async for frame in connection:
            data = frame.encode() if isinstance(frame, str) else frame
            try:
                kind = _frame_kind.decode(data)
            except (msgspec.ValidationError, msgspec.DecodeError):
                kind = _FrameKind()
            if kind.command is not None:
                task = asyncio.create_task(self._command(connection, data))
                pending.add(task)
                task.add_done_callback(pending.discard)
                continue
            try:
                if kind.raw is not None:
                    raw = msgspec.json.decode(data, type=_RawFrame).raw
                    self._publish(messages.encode(self.mapping.pilot_input(raw)))
                elif kind.trim is not None:
                    self.mapping.trim(msgspec.json.decode(data, type=_TrimFrame).trim)
                    self._mapping_changed()
                elif kind.mapping is not None:
                    self.mapping.change(msgspec.json.decode(data, type=_MappingFrame).mapping)
                    self._mapping_changed()
                else:
                    messages.decode(data, PilotInput)
                    self._publish(data)
            except (msgspec.ValidationError, msgspec.DecodeError, ValueError) as error:
                self.inputs_refused += 1
                what = (
                    "mapping refused"
                    if kind.trim is not None or kind.mapping is not None
                    else "pilot input refused"
                )
                await connection.send(json.dumps({"topic": "error", "msg": f"{what}: {error}"}))

    def _publish(self, data: bytes) -> None:
        """Put a PilotInput on the bus and show it to the pages as what the sim is sent."""
        self._pilot.put(data)
        self._latest["pilot"] = data
        self.inputs_published += 1

    def _mapping_changed(self) -> None:
        self._latest["mapping"] = json.dumps(self.mapping.describe()).encode()

    async def _handle(self, connection: ServerConnection) -> None:
        self.clients += 1
        tasks = [asyncio.create_task(self._push(connection)), asyncio.create_task(self._receive(connection))]
        try:
            await asyncio.wait(tasks, return_when=asyncio.FIRST_COMPLETED)
        except ConnectionClosed:
            pass
        finally:
            for task in tasks:
                task.cancel()
            await asyncio.gather(*tasks, return_exceptions=True)
            self.clients -= 1

    # -- life cycle ----------------------------------------------------------------------------

    def _serve_forever(self) -> None:
        asyncio.set_event_loop(self._loop)
        try:
            self._loop.run_until_complete(self._main())
        except BaseException as error:  # reported by start(); the viewer goes on without a cockpit
            self._error = error
            self._ready.set()

    async def _main(self) -> None:
        self._stopped = asyncio.Event()
        async with serve(self._handle, self.host, self.port, process_request=self._http) as server:
            self.port = server.sockets[0].getsockname()[1]
            self._ready.set()
            await self._stopped.wait()

    def start(self, timeout_s: float = 10.0) -> None:
        """Start serving; raises OSError (e.g. the port is taken) if the server cannot listen."""
        self._thread.start()
        if not self._ready.wait(timeout_s):
            raise OSError(f"cockpit server did not start on {self.host}:{self.port} in {timeout_s} s")
        if self._error is not None:
            raise OSError(f"cockpit server cannot listen on {self.host}:{self.port}: {self._error}")

    @property
    def url(self) -> str:
        """The page's address."""
        return f"http://{self.host}:{self.port}/"

    def close(self) -> None:
        """Stop serving and undeclare the bus entities."""
        if self._stopped is not None and self._thread.is_alive():
            self._loop.call_soon_threadsafe(self._stopped.set)
            self._thread.join(5.0)
        for subscriber in self._subscribers:
            subscriber.undeclare()
        self._pilot.undeclare()


def _response(status: HTTPStatus, content_type: str, body: bytes) -> Response:
    # Origin-Agent-Cluster: the 3D view's frame gets a renderer process of its own (module docstring).
    headers = Headers(
        {
            "Content-Type": content_type,
            "Content-Length": str(len(body)),
            "Cache-Control": "no-store",
            "Origin-Agent-Cluster": "?1",
        }
    )
    return Response(status.value, status.phrase, headers, body)
