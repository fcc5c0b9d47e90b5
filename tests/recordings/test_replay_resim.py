"""Replay onto a real bus (byte-exact, run control), re-simulation of a flight with pilot input."""

from __future__ import annotations

import math
import subprocess
import threading
import time
from pathlib import Path

import msgspec
import pytest
import zenoh

from recordings.reader import read_messages
from recordings.replay import Player, load_recorded
from recordings.resim import resimulate
from simulator import bus
from simulator.messages import CommandReply, PilotInput, RunInfo, State, decode, encode
from tests.helpers import FLIGHTLOOP, REPO


@pytest.fixture
def flight(tmp_path: Path, endpoint: str, session) -> Path:
    """A real 3 s fast flight at 500 Hz, recorded, with pilot input sent on the bus while it flies."""
    out = tmp_path / "flight.mcap"
    token = bus.announce(session, "live", "pilot")
    pilot = session.declare_publisher(bus.key("live", "pilot"))
    flying = subprocess.Popen(
        [*FLIGHTLOOP, "fly", "--headless", "--fast", "--duration", "3", "--record", str(out),
         "--bus", endpoint, "--wait-for", "pilot"],
        cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    i = 0
    while flying.poll() is None:
        stick = 0.3 * ((i // 5) % 3 - 1)
        pilot.put(encode(PilotInput(t_ns=i, seq=i, stick_pitch=stick, stick_roll=-stick, source="test")))
        i += 1
        time.sleep(0.002)
    _out, err = flying.communicate(timeout=60)
    token.undeclare()
    assert flying.returncode == 0, err
    return out


def test_resim_of_a_flight_with_pilot_input_is_bit_identical(flight: Path) -> None:
    states = [decode(d, State) for t, _l, _p, d in read_messages(flight) if t.endswith("/state")]
    elevators = {s.controls.elevator_rad for s in states}
    assert len(elevators) >= 2, "the pilot input must have reached the sim for this test to mean anything"
    result = resimulate(flight)
    assert result.compared == len(states) == 1500
    assert result.all_identical, (result.first_mismatch_seq, result.differences)


def _recorded_run(tmp_path: Path, endpoint: str, *args: str) -> Path:
    out = tmp_path / "run.mcap"
    done = subprocess.run(
        [*FLIGHTLOOP, *args, "--fast", "--record", str(out), "--bus", endpoint],
        cwd=REPO, capture_output=True, text=True, timeout=180,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    return out


def test_resim_of_a_scenario_in_shear_gusts_and_turbulence_is_bit_identical(
    tmp_path: Path, endpoint: str
) -> None:
    """The scenario's start, sheared wind and seeded moderate turbulence are rebuilt from the log (its
    attached scenario), so 4 s of the C172's turbulent approach re-simulate bit for bit; so does a
    ``fly --wind --turbulence`` run from its RunInfo alone."""
    scenario = _recorded_run(tmp_path, endpoint, "run", "c172-turbulent-approach", "--duration", "4")
    result = resimulate(scenario)
    assert result.compared == 2000 and result.all_identical, (result.first_mismatch_seq, result.differences)
    windy = _recorded_run(
        tmp_path, endpoint, "fly", "--headless", "--duration", "2", "--wind=3,-4,0", "--turbulence", "light",
        "--seed", "5", "--aircraft", "c172",
    )  # fmt: skip
    result = resimulate(windy)
    assert result.compared == 1000 and result.all_identical, (result.first_mismatch_seq, result.differences)


def test_resim_finds_a_tampered_state(tmp_path: Path, flight: Path) -> None:
    from recordings.recorder import McapRecorder

    messages = list(read_messages(flight))
    tampered = tmp_path / "tampered.mcap"
    with open(tampered, "wb") as stream:
        recorder = McapRecorder(stream, "live", foxglove=False)
        for topic, _log, publish, payload in messages:
            if topic.endswith("/state") and decode(payload, State).seq == 700:
                state = decode(payload, State)
                payload = encode(msgspec.structs.replace(state, alpha_rad=state.alpha_rad + 1e-12))
            recorder.write(topic, payload, publish)
        recorder.close()
    result = resimulate(tampered)
    assert result.first_mismatch_seq == 700 and result.identical == 700
    assert set(result.differences) == {"alpha_rad"}


def test_resim_refuses_a_run_that_loaded_another_aircraft(tmp_path: Path, flight: Path) -> None:
    """A second RunInfo (what a ``load`` command publishes) ends the re-simulation with the reason."""
    from recordings.reader import RecordingError
    from recordings.recorder import McapRecorder
    from simulator.messages import RunInfo

    loaded = tmp_path / "loaded.mcap"
    with open(loaded, "wb") as stream:
        recorder = McapRecorder(stream, "live", foxglove=False)
        for topic, _log, publish, payload in read_messages(flight):
            recorder.write(topic, payload, publish)
            if topic.endswith("/run"):
                info = decode(payload, RunInfo)
                again = msgspec.structs.replace(info, seq=1, t_ns=1_000_000_000, aircraft="f16")
                recorder.write(topic, encode(again), publish)
        recorder.close()
    with pytest.raises(RecordingError, match=r"loaded f16 at 1 s \(a load command\)"):
        resimulate(loaded)


def test_replay_republishes_every_message_byte_exact(tmp_path: Path, endpoint: str, session, flight) -> None:
    """Replay (fast) onto another run, recorded by a real recorder: same payloads, same order."""
    copy = tmp_path / "copy.mcap"
    recorder = subprocess.Popen(
        [*FLIGHTLOOP, "record", "--bus", endpoint, "--run", "copy", "--out", str(copy)],
        cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    bus.wait_for_nodes(session, "copy", ["recorder"], timeout_s=20)
    replay = subprocess.run(
        [*FLIGHTLOOP, "replay", str(flight), "--fast", "--run", "copy", "--bus", endpoint,
         "--wait-for", "recorder"],
        cwd=REPO, capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert replay.returncode == 0, replay.stderr
    _out, err = recorder.communicate(timeout=60)  # the replayed run_ended closes it
    assert recorder.returncode == 0, err
    original = [
        (t.split("/", 2)[2], d) for t, _l, _p, d in read_messages(flight) if t.startswith("flightloop/")
    ]
    replayed = [
        (t.split("/", 2)[2], d) for t, _l, _p, d in read_messages(copy) if t.startswith("flightloop/")
    ]
    assert replayed == original


def _command(session: zenoh.Session, run: str, name: str, payload: bytes | None = None) -> CommandReply:
    replies = list(session.get(bus.key(run, f"cmd/{name}"), payload=payload, timeout=10.0))
    assert len(replies) == 1 and replies[0].ok is not None
    return msgspec.json.decode(replies[0].ok.payload.to_bytes(), type=CommandReply)


def test_replay_answers_run_control_commands(endpoint: str, session, flight) -> None:
    replay = subprocess.Popen(
        [*FLIGHTLOOP, "replay", str(flight), "--paused", "--run", "ctl", "--bus", endpoint],
        cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        bus.wait_for_nodes(session, "ctl", ["replay"], timeout_s=20)
        received: list[int] = []
        session.declare_subscriber(
            bus.key("ctl", "state"), lambda s: received.append(decode(s.payload.to_bytes(), State).t_ns)
        )
        status = _command(session, "ctl", "status")
        assert status.ok and status.paused and status.t_s == 0.0 and status.speed == 1.0
        assert status.end_s == pytest.approx(3.0, abs=0.01)  # the 3 s flight: the timeline's end
        seek = _command(session, "ctl", "seek", b'{"t_s": 2.5}')
        assert seek.ok and seek.t_s == pytest.approx(2.5)
        bad = _command(session, "ctl", "seek", b'{"t_s": 99}')
        assert not bad.ok and "outside the recording" in (bad.error or "")
        bad = _command(session, "ctl", "speed", b'{"speed": -1}')
        assert not bad.ok and "speed" in (bad.error or "")
        assert _command(session, "ctl", "speed", b'{"speed": 2}').speed == 2.0
        time.sleep(0.3)
        assert received == [], "paused: nothing is published"
        assert _command(session, "ctl", "resume").paused is False
        replay.wait(timeout=30)  # 0.5 s of recording at 2x
        assert received and received[0] >= 2_500_000_000
        assert received == sorted(received)
    finally:
        if replay.poll() is None:
            replay.kill()
        replay.communicate(timeout=10)
    assert replay.returncode == 0


def test_player_in_process_paces_seeks_and_loops(flight: Path) -> None:
    recorded = load_recorded(flight)
    got: list[str] = []
    fast = Player(recorded, lambda topic, _payload: got.append(topic), fast=True)
    stats = fast.run()
    assert stats.published == len(recorded.payloads) == len(got)
    assert got[0] == "run" and got[-1] == "events"
    paced_times: list[float] = []
    paced = Player(recorded, lambda *_: paced_times.append(time.perf_counter()), speed=10.0, start_s=2.7)
    started = time.perf_counter()
    stats = paced.run()
    wall = time.perf_counter() - started
    assert stats.sim_s == pytest.approx(0.3, abs=0.01)
    assert wall >= 0.3 / 10.0  # never early: deadlines are waited for
    looped = Player(recorded, lambda *_: None, fast=True, loop=True)
    stopper = threading.Timer(0.5, looped.stop)
    stopper.start()
    assert looped.run().published > len(recorded.payloads)
    with pytest.raises(ValueError, match="outside the recording"):
        Player(recorded, lambda *_: None, start_s=-1.0)


def test_resim_flies_the_integrator_the_run_flew(tmp_path: Path, endpoint: str) -> None:
    """An AB2 run (``fly --integrator ab2``, no scenario) says so in its RunInfo and re-simulates bit for
    bit with AB2 (an RK4 flight of the same script differs, so the check is not integrator-blind)."""
    logs = {}
    for integrator in ("ab2", "rk4"):
        (tmp_path / integrator).mkdir()
        logs[integrator] = _recorded_run(
            tmp_path / integrator, endpoint, "fly", "--headless", "--duration", "2",
            "--integrator", integrator, "--pilot", "3-2-1-1",
        )  # fmt: skip
    infos = [decode(d, RunInfo) for t, _l, _p, d in read_messages(logs["ab2"]) if t.endswith("/run")]
    assert [info.integrator for info in infos] == ["ab2"]
    result = resimulate(logs["ab2"])
    assert result.compared == 1000 and result.all_identical, (result.first_mismatch_seq, result.differences)
    last = {
        name: [decode(d, State) for t, _l, _p, d in read_messages(log) if t.endswith("/state")][-1]
        for name, log in logs.items()
    }
    assert last["ab2"].position_ned_m != last["rk4"].position_ned_m


FLAPS_DOWN = """name = "flaps down"
[[input]]
axis = "flaps"
shape = "step"
amplitude = 20.0
at_s = 0.5
"""


@pytest.mark.parametrize("integrator", ["rk4", "ab2"])
def test_resim_of_a_flight_whose_flaps_move_is_bit_identical(
    tmp_path: Path, endpoint: str, integrator: str
) -> None:
    """A C172 run whose script lowers the flaps from 10° to 30° (its lever from 0.5 s; they move for 2 s):
    the log's controls carry their position tick by tick, and the re-simulation flies it bit for bit
    with either integrator."""
    script = tmp_path / "flaps.toml"
    script.write_text(FLAPS_DOWN)
    log = _recorded_run(
        tmp_path, endpoint, "fly", "--headless", "--duration", "3", "--aircraft", "c172", "--flaps", "10",
        "--speed", "40", "--integrator", integrator, "--pilot", str(script),
    )  # fmt: skip
    states = [decode(d, State) for t, _l, _p, d in read_messages(log) if t.endswith("/state")]
    positions = [s.controls.flap_rad for s in states]
    assert positions[0] == pytest.approx(math.radians(10.0)) and positions[-1] == pytest.approx(
        math.radians(30.0)
    )
    assert len(set(positions)) > 500  # moving for 2 s of the 3 at 500 Hz
    result = resimulate(log)
    assert result.compared == 1500 and result.all_identical, (result.first_mismatch_seq, result.differences)
