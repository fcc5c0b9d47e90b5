"""The platform driver node as a real process: UDP packets on loopback, simulated servos, neutral on
a stale stream, on stop and at the end of a real sim's run."""

from __future__ import annotations

import math
import signal
import socket
import subprocess
import threading
import time

import numpy as np
import pytest

from cueing.experiment import envelope_violations
from cueing.kinematics import inverse_kinematics
from cueing.metrics import delay_s
from cueing.platform import moog_6dof2000e
from simulator import bus, messages
from simulator.messages import Event, PilotInput, PlatformAchieved, PlatformCommand
from simulator.platform_node import FLAG_NEUTRAL, FLAG_SIMULATED, PACKET, PACKET_MAGIC
from simulator.sim_node import SimConfig, SimNode
from tests.helpers import FLIGHTLOOP, wait_until

RUN = "motion"
RATE_HZ = 50.0
GEOMETRY = moog_6dof2000e()


def command(seq: int, surge_m: float) -> PlatformCommand:
    pose = np.array([surge_m, 0.0, 0.0, 0.0, 0.0, 0.0])
    legs = tuple(float(v) for v in inverse_kinematics(GEOMETRY, pose))
    return PlatformCommand(
        t_ns=seq * 16_000_000, seq=seq, algorithm="test", platform=GEOMETRY.name, period_ns=16_000_000,
        position_m=(surge_m, 0.0, 0.0), euler_rad=(0.0, 0.0, 0.0), leg_lengths_m=legs,
        leg_speeds_mps=(0.0,) * 6,
        requested_position_m=(surge_m, 0.0, 0.0), requested_euler_rad=(0.0, 0.0, 0.0), mode="running",
        limited=False, limit_hits_total=0,
    )  # fmt: skip


def surge(seq: int) -> float:
    """A 0.5 Hz, 5 cm surge sine (0.16 m/s peak, inside the Moog's limits), commanded at 62.5 Hz."""
    return 0.05 * math.sin(2.0 * math.pi * 0.5 * seq * 0.016)


class Packets:
    """UDP packets received on a loopback socket, decoded, with their arrival times."""

    def __init__(self) -> None:
        self.socket = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.socket.bind(("127.0.0.1", 0))
        self.socket.settimeout(0.2)
        self.port = self.socket.getsockname()[1]
        self.items: list[tuple[float, tuple]] = []
        self.sizes: set[int] = set()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._receive, daemon=True)
        self._thread.start()

    def _receive(self) -> None:
        while not self._stop.is_set():
            try:
                data = self.socket.recv(2048)
            except TimeoutError:
                continue
            self.sizes.add(len(data))
            self.items.append((time.monotonic(), PACKET.unpack(data)))

    def close(self) -> None:
        self._stop.set()
        self._thread.join(2)
        self.socket.close()


@pytest.fixture
def driver(session, endpoint):
    packets = Packets()
    achieved: list[PlatformAchieved] = []
    sub = session.declare_subscriber(
        bus.key(RUN, "platform_achieved"),
        lambda s: achieved.append(messages.decode(s.payload.to_bytes(), PlatformAchieved)),
    )
    args = ["platform", "--bus", endpoint, "--run", RUN, "--udp", f"127.0.0.1:{packets.port}"]
    process = subprocess.Popen(
        [*FLIGHTLOOP, *args, "--rate", str(RATE_HZ)], stdout=subprocess.PIPE, text=True
    )
    bus.wait_for_nodes(session, RUN, ["platform"], 30.0)
    yield process, packets, achieved
    if process.poll() is None:
        process.kill()
    process.wait(10)
    sub.undeclare()
    packets.close()


def test_commands_go_out_as_udp_packets_the_servos_lag_and_a_stale_stream_or_a_stop_returns_to_neutral(
    session, driver
) -> None:
    process, packets, achieved = driver
    publisher = session.declare_publisher(bus.key(RUN, "platform"))
    for seq in range(150):  # 2.4 s of motion
        publisher.put(messages.encode(command(seq, surge(seq))))
        time.sleep(0.016)
    moving = len(packets.items)
    # the stream stops: after 0.5 s the driver takes the platform back to neutral, within its limits
    neutral = GEOMETRY.neutral_leg_length_m
    assert wait_until(lambda: packets.items[-1][1][2] & FLAG_NEUTRAL)
    assert wait_until(lambda: np.max(np.abs(np.array(packets.items[-1][1][5:11]) - neutral)) < 1e-6)
    assert wait_until(lambda: achieved[-1].mode == "neutral" and "no live command" in achieved[-1].reason)
    assert wait_until(lambda: np.max(np.abs(np.array(achieved[-1].leg_lengths_m) - neutral)) < 1e-5)
    # motion again, then SIGTERM: back to neutral at rest, then exit 0
    for seq in range(150, 200):
        publisher.put(messages.encode(command(seq, surge(seq))))
        time.sleep(0.016)
    process.send_signal(signal.SIGTERM)
    assert process.wait(20) == 0
    assert "stopped in neutral" in process.stdout.read()
    publisher.undeclare()
    time.sleep(0.3)

    assert packets.sizes == {PACKET.size} == {116}
    fields = [item for _t, item in packets.items]
    assert all(f[0] == PACKET_MAGIC and f[1] == 1 and f[2] & FLAG_SIMULATED for f in fields)
    assert [f[3] for f in fields] == list(range(len(fields)))  # the packet counter, nothing lost on loopback
    legs = np.array([f[5:11] for f in fields])
    assert envelope_violations(legs, GEOMETRY, 1.0 / RATE_HZ) == 0
    assert np.max(np.abs(legs[-1] - neutral)) < 1e-6 and np.max(np.abs(legs[-1] - legs[-2])) < 1e-6
    # the set rate: median interval between arrivals (robust to this shared host's stalls), within 25 %
    arrivals = np.array([t for t, _f in packets.items])
    assert np.median(np.diff(arrivals)) == pytest.approx(1.0 / RATE_HZ, rel=0.25)
    # the pose in each packet is the pose of its legs: surge while moving
    assert np.max(np.abs([f[11] for f in fields[:moving]])) > 0.04
    # the servos lag the command: achieved surge vs the surge of the command each period took
    tracking = [a for a in achieved if a.mode == "tracking" and a.command_seq < 150]
    commanded = np.array([surge(a.command_seq) for a in tracking])
    got = np.array([a.position_m[0] for a in tracking])
    lag = delay_s(commanded, got, 1.0 / RATE_HZ)
    assert 0.0 < lag <= 0.2, lag  # servo lag ≈ 2ζ/ωn = 37 ms, plus up to a period of sampling
    assert np.max(np.abs(got - commanded)) > 1e-3  # achieved ≠ commanded


def test_a_destination_off_loopback_needs_allow_network() -> None:
    result = subprocess.run(
        [*FLIGHTLOOP, "platform", "--udp", "192.0.2.1:47100"], capture_output=True, text=True, timeout=60
    )
    assert result.returncode == 2
    assert result.stderr.count("\n") == 1 and "--allow-network" in result.stderr


def test_at_the_end_of_a_run_the_sim_brings_the_platform_home_and_the_driver_says_why(
    session, driver
) -> None:
    """A real-time sim with cueing and the driver process on loopback: the run ends (its duration flown)
    with the platform away from neutral; the sim streams stopping commands until the legs rest in
    neutral, the driver follows inside all four limits and reports the sim's reason."""
    process, packets, achieved = driver
    commands: list[PlatformCommand] = []
    events: list[Event] = []
    subs = [
        session.declare_subscriber(
            bus.key(RUN, "platform"),
            lambda s: commands.append(messages.decode(s.payload.to_bytes(), PlatformCommand)),
        ),
        session.declare_subscriber(
            bus.key(RUN, "events"), lambda s: events.append(messages.decode(s.payload.to_bytes(), Event))
        ),
    ]
    config = SimConfig(run=RUN, rate_hz=120.0, duration_s=2.0, cueing="classical", cueing_rate_hz=60.0)
    node = SimNode(config, session)
    pilot = session.declare_publisher(bus.key(RUN, "pilot"))
    pilot.put(messages.encode(PilotInput(t_ns=0, seq=0, stick_roll=0.4, source="test")))
    try:
        node.run(threading.Event())
    finally:
        node.close()
        pilot.undeclare()
    assert wait_until(lambda: any(e.kind == "run_ended" for e in events))
    neutral = GEOMETRY.neutral_leg_length_m
    flown = [c for c in commands if c.mode == "running"]
    home = [c for c in commands if c.mode == "stopping"]
    assert np.max(np.abs(np.array(flown[-1].leg_lengths_m) - neutral)) > 1e-3  # away when the run ended
    assert home and {c.fault_reason for c in home} == {"run ended: flew 2 s"}
    assert np.max(np.abs(np.array(home[-1].leg_lengths_m) - neutral)) < 1e-9
    kinds = [e.kind for e in events]
    assert kinds.index("cueing_stopped") < kinds.index("run_ended")
    # the driver: neutral flag, the sim's reason, legs sent and achieved home, within the limits all along
    assert wait_until(
        lambda: achieved[-1].reason == "sim cueing stopping: run ended: flew 2 s (no command since)"
    )
    assert wait_until(lambda: np.max(np.abs(np.array(achieved[-1].leg_lengths_m) - neutral)) < 1e-5)
    fields = [item for _t, item in packets.items]
    legs = np.array([f[5:11] for f in fields])
    assert fields[-1][2] & FLAG_NEUTRAL and np.max(np.abs(legs[-1] - neutral)) < 1e-6
    assert np.max(np.abs(legs - neutral)) > 1e-3  # the driver did move the platform during the run
    assert envelope_violations(legs, GEOMETRY, 1.0 / RATE_HZ) == 0
    process.send_signal(signal.SIGTERM)
    assert process.wait(20) == 0
    for sub in subs:
        sub.undeclare()
