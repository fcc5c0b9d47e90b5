"""load() arrays and units, CSV export, log info, foreign/corrupt files, the Foxglove pose channels."""

from __future__ import annotations

import csv
import math
import subprocess
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.writer import Writer

from recordings import foxglove, load
from recordings.dataset import unit_of
from recordings.export import export_csv
from recordings.reader import RecordingError
from recordings.recorder import McapRecorder
from simulator import bus
from simulator.messages import Event, encode
from tests.helpers import FLIGHTLOOP, REPO

RUN = "data"


def _write(path: Path, state_factory, n: int = 500) -> list:
    states = [state_factory(i) for i in range(n)]
    with open(path, "wb") as stream:
        recorder = McapRecorder(stream, RUN)
        for i, state in enumerate(states):
            recorder.write(bus.key(RUN, "state"), encode(state), 10_000 + i)
        recorder.close()
    return states


def test_load_gives_arrays_with_units_on_sim_time(tmp_path: Path, state_factory) -> None:
    path = tmp_path / "d.mcap"
    states = _write(path, state_factory)
    recording = load(path)
    state = recording["state"]
    assert len(state) == len(states)
    np.testing.assert_array_equal(state.t_s, [s.t_ns * 1e-9 for s in states])
    np.testing.assert_array_equal(state["position_ned_m.e"], [s.position_ned_m[1] for s in states])
    np.testing.assert_array_equal(state["omega_body_radps.y"], [s.omega_body_radps[1] for s in states])
    np.testing.assert_array_equal(state["controls.throttle"], [s.controls.throttle for s in states])
    assert state["seq"].dtype == np.int64 and state["aircraft"][0] == "c172"
    assert state.units["position_ned_m.e"] == "m" and state.units["v_ned_mps.d"] == "m/s"
    assert state.units["specific_force_body_mps2.z"] == "m/s^2" and state.units["q_body_to_ned.w"] == "1"
    assert state.units["euler_rad.theta"] == "rad" and state.units["qbar_pa"] == "Pa"
    assert recording["foxglove/tf"].units["translation.x"] == "m"
    assert recording.interpolate("state", "h_msl_m", np.array([0.0005]))[0] == pytest.approx(1000.0 + 0.5e-3)
    with pytest.raises(KeyError, match="no column 'nope'"):
        state["nope"]
    assert unit_of("rate_hz") == "Hz" and unit_of("mystery") == ""


def test_csv_export_holds_the_exact_values(tmp_path: Path, state_factory) -> None:
    path = tmp_path / "d.mcap"
    states = _write(path, state_factory, 50)
    files = export_csv(load(path), tmp_path / "csv")
    assert {f.name for f in files} == {"state.csv", "foxglove__tf.csv", "foxglove__pose.csv"}
    with open(tmp_path / "csv" / "state.csv", newline="") as stream:
        rows = list(csv.DictReader(stream))
    assert len(rows) == 50
    assert [float(r["v_ned_mps.d [m/s]"]) for r in rows] == [s.v_ned_mps[2] for s in states]
    assert rows[3]["t_s [s]"] == repr(0.003)


def test_log_info_and_export_commands(tmp_path: Path, state_factory) -> None:
    path = tmp_path / "d.mcap"
    _write(path, state_factory, 100)
    info = subprocess.run([*FLIGHTLOOP, "log", "info", str(path)], cwd=REPO, capture_output=True, text=True)
    assert info.returncode == 0, info.stderr
    assert f"{bus.key(RUN, 'state')}: 100" in info.stdout and "foxglove.FrameTransform" in info.stdout
    export = subprocess.run(
        [*FLIGHTLOOP, "log", "export", str(path), str(tmp_path / "out")],
        cwd=REPO,
        capture_output=True,
        text=True,
    )
    assert export.returncode == 0 and (tmp_path / "out" / "state.csv").is_file()


def test_log_info_lists_the_events_and_says_which_are_not_events(tmp_path: Path) -> None:
    path = tmp_path / "e.mcap"
    with open(path, "wb") as stream:
        recorder = McapRecorder(stream, RUN)
        good = Event(t_ns=62_895_000_000, seq=0, kind="touchdown", text="left_main at 0.47 m/s sink")
        recorder.write(bus.key(RUN, "events"), encode(good), 62_895_000_000)
        recorder.write(bus.key(RUN, "events"), b'{"t_ns": "soon"}', 63_000_000_000)
        recorder.write(
            bus.key(RUN, "events"),
            encode(Event(t_ns=70_000_000_000, seq=1, kind="run_ended")),
            70_000_000_000,
        )
        recorder.close()
    info = subprocess.run(
        [*FLIGHTLOOP, "log", "info", str(path), "--events"], cwd=REPO, capture_output=True, text=True
    )
    assert info.returncode == 0, info.stderr
    lines = info.stdout.splitlines()
    events = lines[lines.index("events:") + 1 :]
    assert events[0] == "      62.895 s touchdown: left_main at 0.47 m/s sink"
    assert " s (not a valid Event on flightloop/" in events[1] and "at `$.t_ns`" in events[1]
    assert events[2] == "      70.000 s run_ended"
    plain = subprocess.run([*FLIGHTLOOP, "log", "info", str(path)], cwd=REPO, capture_output=True, text=True)
    assert "events:" not in plain.stdout.splitlines()


@pytest.mark.parametrize("kind", ["foreign", "truncated", "corrupt"])
def test_bad_files_give_one_line_errors(tmp_path: Path, state_factory, kind: str) -> None:
    path = tmp_path / f"{kind}.mcap"
    if kind == "foreign":
        with open(path, "wb") as stream:  # valid MCAP of another profile and schema
            writer = Writer(stream)
            writer.start(profile="ros2", library="someone else")
            schema = writer.register_schema("std_msgs/String", "ros2msg", b"string data")
            channel = writer.register_channel("/chatter", "cdr", schema)
            writer.add_message(channel, 1, b"\x00\x01\x00\x00", 1)
            writer.finish()
        match = "not a flightloop recording"
    else:
        _write(path, state_factory, 3000)
        data = bytearray(path.read_bytes())
        if kind == "truncated":
            data = data[: len(data) // 2]
        else:  # flip bytes in the middle of the first chunk's compressed data
            with open(path, "rb") as stream:
                chunk = make_reader(stream).get_summary().chunk_indexes[0]
            middle = chunk.chunk_start_offset + chunk.chunk_length // 2
            data[middle : middle + 64] = bytes(b ^ 0x5A for b in data[middle : middle + 64])
        path.write_bytes(bytes(data))
        match = kind
    with pytest.raises(RecordingError, match=match) as info:
        load(path)
    assert str(path) in str(info.value)
    for command in (["log", "export", str(path), str(tmp_path / "x")], ["replay", str(path), "--fast"]):
        result = subprocess.run([*FLIGHTLOOP, *command], cwd=REPO, capture_output=True, text=True, timeout=60)
        assert result.returncode == 2, result.stderr
        assert "Traceback" not in result.stderr and len(result.stderr.strip().splitlines()) == 1
        assert str(path) in result.stderr


def _rotate(q: tuple[float, float, float, float], v: tuple[float, float, float]) -> tuple[float, ...]:
    return tuple(
        foxglove.quat_multiply(foxglove.quat_multiply(q, (0.0, *v)), (q[0], -q[1], -q[2], -q[3]))[1:]
    )


def test_foxglove_pose_is_the_state_in_enu(state_factory) -> None:
    """Heading east, 100 m up: Foxglove's world (ENU) sees x_body along +x (east), z_body down (-z)."""
    import msgspec

    yaw = math.pi / 2
    state = msgspec.structs.replace(
        state_factory(1234),
        position_ned_m=(10.0, 20.0, -100.0),
        q_body_to_ned=(math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)),
    )
    derived = foxglove.pose_messages(encode(state))
    tf = msgspec.json.decode(derived[foxglove.TF_TOPIC], type=foxglove.FrameTransform)
    assert (tf.parent_frame_id, tf.child_frame_id) == ("world", "aircraft")
    assert (tf.translation.x, tf.translation.y, tf.translation.z) == (20.0, 10.0, 100.0)
    assert (tf.timestamp.sec, tf.timestamp.nsec) == (1, 234_000_000)
    q = (tf.rotation.w, tf.rotation.x, tf.rotation.y, tf.rotation.z)
    np.testing.assert_allclose(_rotate(q, (1.0, 0.0, 0.0)), (1.0, 0.0, 0.0), atol=1e-15)
    np.testing.assert_allclose(_rotate(q, (0.0, 0.0, 1.0)), (0.0, 0.0, -1.0), atol=1e-15)
    pose = msgspec.json.decode(derived[foxglove.POSE_TOPIC], type=foxglove.PoseInFrame)
    assert pose.frame_id == "world" and pose.pose.position == tf.translation
    schema = foxglove.json_schema(foxglove.FrameTransform)
    assert set(schema["properties"]) == {
        "timestamp",
        "parent_frame_id",
        "child_frame_id",
        "translation",
        "rotation",
    }


def test_the_run_in_effect_over_a_window_and_a_load_inside_it(tmp_path: Path, state_factory) -> None:
    """A log whose run was loaded anew at 10 s (a second RunInfo, another aircraft): each window gets the
    RunInfo in effect at its start; one spanning the load, or a log with no RunInfo, is refused by name."""
    from simulator.messages import RunInfo

    path = tmp_path / "loaded.mcap"
    with open(path, "wb") as stream:
        recorder = McapRecorder(stream, RUN)
        for seq, (t_s, aircraft) in enumerate(((0.0, "navion"), (10.0, "c172"))):
            info = RunInfo(
                t_ns=round(t_s * 1e9), seq=seq, aircraft=aircraft, rate_hz=100.0, dt_ns=10_000_000,
                mode="fast", seed=0, version="test", start_wall_ns=0, trim_altitude_m=1000.0,
                trim_tas_mps=50.0,
            )  # fmt: skip
            recorder.write(bus.key(RUN, "run"), encode(info), 1)
        recorder.close()
    recording = load(path)
    assert recording.run_at(2.0, 8.0)["aircraft"] == "navion"
    assert recording.run_at(12.0, 18.0)["aircraft"] == "c172"
    assert recording.run_at(0.0, 10.0)["aircraft"] == "navion"  # ends where the next begins
    with pytest.raises(ValueError, match=r"the run changed at 10 s \(a load\), inside the window 5-15 s"):
        recording.run_at(5.0, 15.0)
    _write(tmp_path / "bare.mcap", state_factory, 10)
    with pytest.raises(ValueError, match="no RunInfo at or before 0 s"):
        load(tmp_path / "bare.mcap").run_at(0.0, 1.0)
