"""``flightloop platform``: the motion-platform driver node.

Takes the sim's :class:`~simulator.messages.PlatformCommand` (topic ``platform``), and at a fixed wall
rate (``--rate``, default 60 Hz, the Moog host rate) sends the actuators their leg lengths as one UDP
datagram per period, and (``--simulate``, the default, for a bench without hardware) simulates the
actuators and publishes what they achieve (topic ``platform_achieved``,
:class:`~simulator.messages.PlatformAchieved`).

**UDP packet** (:data:`PACKET`, 116 bytes, big-endian / network order, no padding)::

    offset size type      field
    0      4    char[4]   magic b"FLPT"
    4      2    uint16    format version (1)
    6      2    uint16    flags: bit 0 = returning to / holding neutral (no live command), bit 1 = simulated
    8      4    uint32    packet counter (from 0, wraps at 2**32)
    12     8    uint64    sim time of the command behind this packet, ns
    20     48   float64×6 leg lengths, joint to joint, m (legs 1-6 in the platform geometry's order)
    68     48   float64×6 pose of those legs: x, y, z m; roll, pitch, yaw rad (platform frame, ZYX,
                          relative to neutral)

Doubles, not float32: float32 rounding of a 1.3 m leg (1e-7 m) differentiated twice at 60 Hz is
≈ 4e-4 m/s² of acceleration noise, enough to blur the limit checks.

Destination ``--udp HOST:PORT`` (default 127.0.0.1:47100, loopback); a host that is not loopback needs
``--allow-network``.

**Safety.** The commands pass through the driver's own :class:`cueing.safety.SafetyStage` at the
driver's rate, so the legs sent stay inside the stroke, speed, acceleration and jerk limits whatever
arrives (already-limited commands pass unchanged). When no command has arrived for
:data:`STALE_AFTER_S` (sim paused or gone, network down), when the sim's commands say "stopping" or
"fault" (the sim brings the platform home at the end of its run,
:meth:`simulator.cueing_stage.CueingStage.finish`; the achieved reason then quotes the sim's, e.g.
"sim cueing stopping: run ended: flew 6 s"), or on stop (SIGINT/SIGTERM), the stage drives the legs
back to neutral within those limits; on stop the node exits once the legs are at rest in neutral (or
after :data:`STOP_TIMEOUT_S`).

**Simulated servos** (:class:`ServoBank`): each actuator a second-order position loop,
ẍ = ωn²(u − x) − 2ζωn ẋ, ωn = 2π·6 Hz, ζ = 0.7 (a stiff electric actuator's position loop; its lag is
≈ 2ζ/ωn ≈ 37 ms), with the speed and acceleration clipped to the platform's leg limits, integrated
semi-implicitly at 1 kHz. The achieved pose is the forward kinematics of the achieved legs.
"""

from __future__ import annotations

import argparse
import ipaddress
import math
import signal
import socket
import struct
import threading
import time
from dataclasses import dataclass

import msgspec
import numpy as np
import zenoh

from cueing.kinematics import forward_kinematics
from cueing.platform import PlatformGeometry
from cueing.safety import SafetyStage
from simulator import messages
from simulator.bus import announce, key, open_session
from simulator.cueing_stage import platform_geometry
from simulator.messages import PlatformAchieved, PlatformCommand

PACKET = struct.Struct(">4sHHIQ6d6d")
"""The UDP packet layout (module docstring)."""
PACKET_MAGIC = b"FLPT"
PACKET_VERSION = 1
FLAG_NEUTRAL = 1
FLAG_SIMULATED = 2
DEFAULT_UDP = "127.0.0.1:47100"
STALE_AFTER_S = 0.5
"""No command for this long (wall time) and the platform returns to neutral."""
STOP_TIMEOUT_S = 10.0
SERVO_NATURAL_FREQUENCY_RADPS = 2.0 * math.pi * 6.0
SERVO_DAMPING = 0.7
SERVO_SUBSTEP_S = 1e-3


@dataclass
class ServoBank:
    """Six simulated actuators (module docstring): lengths and speeds, limits from the geometry."""

    geometry: PlatformGeometry
    length_m: np.ndarray
    speed_mps: np.ndarray

    @classmethod
    def at_neutral(cls, geometry: PlatformGeometry) -> ServoBank:
        """At rest in the neutral pose."""
        return cls(geometry, np.full(6, geometry.neutral_leg_length_m), np.zeros(6))

    def step(self, command_m: np.ndarray, dt_s: float) -> None:
        """Follow ``command_m`` (6 leg lengths, m) for ``dt_s`` seconds."""
        g = self.geometry
        steps = max(1, round(dt_s / SERVO_SUBSTEP_S))
        h = dt_s / steps
        wn, zeta = SERVO_NATURAL_FREQUENCY_RADPS, SERVO_DAMPING
        for _ in range(steps):
            accel = wn * wn * (command_m - self.length_m) - 2.0 * zeta * wn * self.speed_mps
            accel = np.clip(accel, -g.leg_acceleration_max_mps2, g.leg_acceleration_max_mps2)
            self.speed_mps = np.clip(self.speed_mps + accel * h, -g.leg_speed_max_mps, g.leg_speed_max_mps)
            self.length_m = self.length_m + self.speed_mps * h


def pack(
    counter: int, t_ns: int, legs_m: np.ndarray, pose: np.ndarray, neutral: bool, simulated: bool
) -> bytes:
    """One UDP packet (:data:`PACKET`)."""
    flags = (FLAG_NEUTRAL if neutral else 0) | (FLAG_SIMULATED if simulated else 0)
    return PACKET.pack(PACKET_MAGIC, PACKET_VERSION, flags, counter % 2**32, t_ns, *legs_m, *pose)


def udp_destination(text: str, allow_network: bool) -> tuple[str, int]:
    """``HOST:PORT`` as a socket address; ValueError for a bad one, or a non-loopback host without
    ``allow_network``."""
    host, sep, port_text = text.rpartition(":")
    if not sep or not port_text.isdigit() or not 0 < int(port_text) < 65536:
        raise ValueError(f"--udp {text!r}: expected HOST:PORT with a port in 1-65535")
    try:
        address = ipaddress.ip_address(socket.gethostbyname(host))
    except (OSError, ValueError):
        raise ValueError(f"--udp {text!r}: cannot resolve host {host!r}") from None
    if not address.is_loopback and not allow_network:
        raise ValueError(f"--udp {text!r}: {host} is not loopback; pass --allow-network to send there")
    return str(address), int(port_text)


class CommandInbox:
    """The latest valid PlatformCommand for this platform and when it came (monotonic s); rejects counted."""

    def __init__(self, platform: str) -> None:
        self.platform = platform
        self.latest: PlatformCommand | None = None
        self.received_s = -math.inf
        self.rejected = 0
        self.last_error = ""

    def on_sample(self, sample: zenoh.Sample) -> None:
        """Zenoh callback: keep a valid command for this platform (never raises)."""
        try:
            command = messages.decode(sample.payload.to_bytes(), PlatformCommand)
        except (msgspec.ValidationError, msgspec.DecodeError) as error:
            self.rejected += 1
            self.last_error = f"bad platform command: {error}"
            return
        if command.platform != self.platform:
            self.rejected += 1
            self.last_error = f"command for platform {command.platform!r}, this driver is {self.platform!r}"
            return
        self.latest, self.received_s = command, time.monotonic()


class PlatformDriver:
    """Commands → safety stage → legs sent → servos → achieved pose, one driver period per :meth:`step`."""

    def __init__(self, geometry: PlatformGeometry, simulate: bool = True) -> None:
        self.geometry = geometry
        self.simulate = simulate
        self.stage = SafetyStage(geometry)
        self.safety = self.stage.initial_state()
        self.servos = ServoBank.at_neutral(geometry)
        self.achieved_pose = np.zeros(6)
        self.stopping = False

    def step(self, command: PlatformCommand | None, fresh: bool, dt_s: float) -> tuple[np.ndarray, bool]:
        """Advance one period toward ``command`` (neutral if None, not ``fresh`` or stopping); returns
        the legs to send (m) and whether the platform is returning to / holding neutral."""
        neutral = self.stopping or command is None or not fresh or command.mode != "running"
        if neutral:
            self.stage.stop(self.safety)
            pose = None
        else:
            self.stage.reset(self.safety)
            pose = np.array([*command.position_m, *command.euler_rad])
        legs = self.stage.step(self.safety, pose, dt_s)
        if self.simulate:
            self.servos.step(legs, dt_s)
            self.achieved_pose = forward_kinematics(self.geometry, self.servos.length_m, self.achieved_pose)
        return legs, neutral

    def sent_pose(self) -> np.ndarray:
        """The pose of the legs last sent (forward kinematics)."""
        return self.stage.achieved_pose(self.safety)

    def at_rest_in_neutral(self) -> bool:
        """Legs sent at neutral and at rest (1e-6 m, m/s, m/s²), and the (simulated) achieved ones too."""
        n = self.geometry.neutral_leg_length_m
        achieved = not self.simulate or (
            np.max(np.abs(self.servos.length_m - n)) < 1e-6 and np.max(np.abs(self.servos.speed_mps)) < 1e-6
        )
        return self.stage.at_rest_in_neutral(self.safety, tolerance=1e-6) and bool(achieved)


def neutral_reason(driver: PlatformDriver, command: PlatformCommand | None, fresh: bool) -> str:
    """Why the platform is returning to or holding neutral: this driver stopping, the sim's cueing
    stopping or faulted (its reason, e.g. "run ended: flew 6 s"), or no live command."""
    if driver.stopping:
        return "stopping"
    if command is not None and command.mode != "running":
        return f"sim cueing {command.mode}: {command.fault_reason}" + ("" if fresh else " (no command since)")
    return "no live command"


def _vec(values: np.ndarray) -> tuple[float, ...]:
    return tuple(float(v) for v in values)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The node's options (the bus options are added by the CLI)."""
    parser.add_argument("--platform", default="moog", help="platform preset (default moog)")
    parser.add_argument("--rate", type=float, default=60.0, help="packets per second, Hz (default 60)")
    parser.add_argument(
        "--udp", default=DEFAULT_UDP, metavar="HOST:PORT", help=f"destination (default {DEFAULT_UDP})"
    )
    parser.add_argument(
        "--allow-network", action="store_true", help="allow a --udp host that is not loopback"
    )
    parser.add_argument(
        "--simulate",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="simulate the actuators and publish platform_achieved (default; --no-simulate: hardware)",
    )


def run(args: argparse.Namespace) -> int:
    """Drive the platform until SIGINT/SIGTERM, then bring it to neutral; returns the exit code."""
    if not (math.isfinite(args.rate) and 1.0 <= args.rate <= 1000.0):
        raise ValueError(f"--rate {args.rate}: must be 1-1000 Hz")
    geometry = platform_geometry(args.platform)
    destination = udp_destination(args.udp, args.allow_network)
    stop = threading.Event()
    previous = {sig: signal.signal(sig, lambda *_: stop.set()) for sig in (signal.SIGINT, signal.SIGTERM)}
    session = open_session(args.bus)
    try:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as udp:
            drive(session, args.run, geometry, udp, destination, args.rate, args.simulate, stop)
    finally:
        session.close()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return 0


def drive(
    session: zenoh.Session,
    run_name: str,
    geometry: PlatformGeometry,
    udp: socket.socket,
    destination: tuple[str, int],
    rate_hz: float,
    simulate: bool,
    stop: threading.Event,
) -> None:
    """The driver loop at ``rate_hz`` (wall time, deadline based) until ``stop``, then back to neutral."""
    inbox = CommandInbox(geometry.name)
    subscriber = session.declare_subscriber(key(run_name, "platform"), inbox.on_sample)
    publisher = session.declare_publisher(key(run_name, "platform_achieved"))
    token = announce(session, run_name, "platform")
    driver = PlatformDriver(geometry, simulate)
    period_s = 1.0 / rate_hz
    print(
        f"flightloop platform: {geometry.name} -> udp {destination[0]}:{destination[1]} at {rate_hz:g} Hz"
        f"{', simulated actuators' if simulate else ''}",
        flush=True,
    )
    counter, start, stop_deadline = 0, time.monotonic(), math.inf
    try:
        while True:
            if stop.is_set() and not driver.stopping:
                driver.stopping, stop_deadline = True, time.monotonic() + STOP_TIMEOUT_S
            command = inbox.latest
            fresh = time.monotonic() - inbox.received_s <= STALE_AFTER_S
            legs, neutral = driver.step(command, fresh, period_s)
            t_ns = 0 if command is None else command.t_ns
            udp.sendto(pack(counter, t_ns, legs, driver.sent_pose(), neutral, simulate), destination)
            if simulate:
                reason = neutral_reason(driver, command, fresh) if neutral else ""
                achieved = PlatformAchieved(
                    t_ns=t_ns, seq=counter, platform=geometry.name, simulated=True,
                    position_m=_vec(driver.achieved_pose[:3]), euler_rad=_vec(driver.achieved_pose[3:]),
                    leg_lengths_m=_vec(driver.servos.length_m), leg_speeds_mps=_vec(driver.servos.speed_mps),
                    command_seq=-1 if command is None else command.seq,
                    mode="neutral" if neutral else "tracking", reason=reason,
                )  # fmt: skip
                publisher.put(messages.encode(achieved))
            counter += 1
            if driver.stopping and (driver.at_rest_in_neutral() or time.monotonic() > stop_deadline):
                break
            time.sleep(max(0.0, start + counter * period_s - time.monotonic()))
    finally:
        token.undeclare()
        publisher.undeclare()
        subscriber.undeclare()
    print(
        f"flightloop platform: stopped in neutral after {counter} packets, {inbox.rejected} rejected commands"
    )
