"""Logs recorded with earlier message schemas stay readable and replayable.

``tests/data/old_logs/navion-3-2-1-1-18ecec3.mcap`` is a real log of flightloop at 18ecec3 (State
schema version 1: no lat/lon, EAS, CAS, forces or moments; see its README). It replays over a real
Zenoh session as current States, loads, exports and re-simulates; logs rewritten from a current one
check the scenario's origin, a future and an unknown version, and that current logs pass unchanged.
"""

from __future__ import annotations

import json
import math
import subprocess
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import closing
from dataclasses import replace
from pathlib import Path
from typing import Any

import msgspec
import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer

from recordings import load
from recordings.reader import RecordingError, read_messages
from recordings.replay import load_recorded
from recordings.resim import resimulate
from recordings.upgrade import REQUIRED_FIELDS, UPGRADE_NOTES, UPGRADES, Upgrader
from simulator import bus
from simulator.atmosphere import P0_PA, isa
from simulator.cli import main
from simulator.messages import SCHEMA_VERSION_KEY, TOPICS, State, decode
from tests.helpers import FLIGHTLOOP, REPO, free_port, wait_until

OLD_LOG = REPO / "tests" / "data" / "old_logs" / "navion-3-2-1-1-18ecec3.mcap"
ADDED_IN_2 = ("lat_deg", "lon_deg", "eas_mps", "cas_mps", "force_aero_body_n", "moment_aero_body_nm",
              "force_propulsion_body_n", "moment_propulsion_body_nm")  # fmt: skip
"""The State fields schema version 2 added."""
FORCES = ADDED_IN_2[4:]


def rewrite_log(
    source: Path,
    out: Path,
    schema: Callable[[str, dict[str, Any]], dict[str, Any]],
    message: Callable[[str, dict[str, Any]], dict[str, Any]],
) -> None:
    """Copy the MCAP log ``source`` to ``out`` (metadata, attachments, channels) with every JSON Schema
    passed through ``schema(name, schema)`` and every flightloop message through ``message(topic,
    value)``: how a log of another schema version is made from a current one."""
    with source.open("rb") as stream, out.open("wb") as sink:
        reader = make_reader(stream)
        summary = reader.get_summary()
        assert summary is not None
        writer = Writer(sink, compression=CompressionType.ZSTD)
        writer.start(profile="", library="test rewrite")
        for record in reader.iter_metadata():
            writer.add_metadata(record.name, dict(record.metadata))
        for attachment in reader.iter_attachments():
            writer.add_attachment(
                attachment.create_time, attachment.log_time, attachment.name, attachment.media_type,
                attachment.data,
            )  # fmt: skip
        schema_ids = {
            sid: writer.register_schema(
                s.name, s.encoding, json.dumps(schema(s.name, json.loads(s.data))).encode()
            )
            for sid, s in summary.schemas.items()
        }
        channel_ids = {
            cid: writer.register_channel(c.topic, c.message_encoding, schema_ids.get(c.schema_id, 0))
            for cid, c in summary.channels.items()
        }
        for _schema, channel, record in reader.iter_messages(log_time_order=False):
            data = record.data
            if channel.topic.startswith("flightloop/"):
                data = json.dumps(message(channel.topic, json.loads(data))).encode()
            writer.add_message(
                channel_ids[channel.id], record.log_time, data, record.publish_time, record.sequence
            )
        writer.finish()


def as_version_1(name: str, schema: dict[str, Any]) -> dict[str, Any]:
    """A State schema as 18ecec3 wrote it: without the fields version 2 added and without a version."""
    schema = {k: v for k, v in schema.items() if k != SCHEMA_VERSION_KEY}
    if name == "State":
        schema["properties"] = {k: v for k, v in schema["properties"].items() if k not in ADDED_IN_2}
        schema["required"] = [k for k in schema["required"] if k not in ADDED_IN_2]
    return schema


def state_as_version_1(topic: str, value: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in value.items() if k not in ADDED_IN_2} if topic.endswith("/state") else value


@pytest.fixture(scope="module")
def scenario_log(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A current log of 0.2 s of the C172 take-off scenario (origin 47.25 N, 11.35 E), flown by a SimNode
    in this process and written by the recorder's McapRecorder, its scenario attached."""
    from recordings.recorder import McapRecorder
    from simulator.scenario import load_scenario
    from simulator.sim_node import SimNode

    out = tmp_path_factory.mktemp("scenario") / "takeoff.mcap"
    config = replace(load_scenario("c172-takeoff").config, mode="fast", duration_s=0.2, run="live")
    assert config.scenario
    received: list[tuple[str, bytes, int]] = []
    with closing(bus.open_session(f"tcp/127.0.0.1:{free_port()}")) as session:
        subscriber = session.declare_subscriber(
            bus.key("live", "**"),
            lambda sample: received.append((str(sample.key_expr), sample.payload.to_bytes(), time.time_ns())),
        )
        node = SimNode(config, session)
        try:
            node.run(threading.Event())
        finally:
            node.close()
        assert wait_until(
            lambda: any(key.endswith("/events") and b"run_ended" in data for key, data, _t in received)
        )
        subscriber.undeclare()
    with out.open("wb") as stream:
        recorder = McapRecorder(stream, "live")
        for message in received:
            recorder.write(*message)
        recorder.close()
    return out


def states_of(
    messages: Iterator[tuple[str, int, int, bytes]] | list[tuple[str, int, int, bytes]],
) -> list[State]:
    return [decode(payload, State) for topic, _l, _p, payload in messages if topic.endswith("/state")]


def test_old_log_replays_over_zenoh_as_current_states(endpoint: str, session) -> None:
    """The viewer's and the cockpit's path: every State the replay publishes decodes and validates as
    the current State (derived lat/lon, EAS, CAS; forces null), the other topics byte for byte."""
    from web.viewer import _state_problem, flight_readout

    received: dict[str, list[bytes]] = {}
    subscriber = session.declare_subscriber(
        bus.key("old", "**"),
        lambda sample: received.setdefault(str(sample.key_expr).rsplit("/", 1)[-1], []).append(
            sample.payload.to_bytes()
        ),
    )
    token = bus.announce(session, "old", "listener")
    try:
        replay = subprocess.run(
            [*FLIGHTLOOP, "replay", str(OLD_LOG), "--fast", "--run", "old", "--bus", endpoint,
             "--wait-for", "listener"],
            cwd=REPO, capture_output=True, text=True, timeout=60,
        )  # fmt: skip
        assert replay.returncode == 0, replay.stderr
        assert wait_until(
            lambda: len(received.get("events", [])) >= 2 and len(received.get("state", [])) >= 400
        )
    finally:
        token.undeclare()
        subscriber.undeclare()
    assert (
        "replay: upgraded flightloop/live/state: 400 State message(s) from schema version 1 to 2"
        in replay.stdout
    )
    assert "origin (0, 0) of a fly run" in replay.stdout
    states = [decode(payload, State) for payload in received["state"]]
    assert [s.seq for s in states] == list(range(400))
    for state in states:
        assert all(getattr(state, f) is None for f in FORCES)
        assert all(math.isfinite(getattr(state, f)) for f in ("lat_deg", "lon_deg", "eas_mps", "cas_mps"))
        assert _state_problem(state) is None
    assert "airspeed" in flight_readout(states[-1])
    recorded = {}
    for topic, _l, _p, payload in read_messages(OLD_LOG):
        recorded.setdefault(topic.rsplit("/", 1)[-1], []).append(payload)
    for topic in ("run", "events", "loop"):
        assert received[topic] == recorded[topic]
    # North of the origin the latitude grows by 1/M per metre (M = 6 335 439 m at the equator, WGS-84)
    last = states[-1]
    assert last.position_ned_m[0] > 200
    assert last.lat_deg == pytest.approx(math.degrees(last.position_ned_m[0] / 6_335_439.0), rel=1e-6)
    assert last.lon_deg == pytest.approx(math.degrees(last.position_ned_m[1] / 6_378_137.0), abs=1e-12)


def test_derived_air_data_match_the_atmosphere() -> None:
    """EAS and CAS of the old log's States against the US 1976 table and the textbook CAS expansion.

    At the trim (1000 m, 53.6 m/s) the table's σ = ρ/ρ0 = 1.1117/1.2250 gives EAS = TAS √σ (its four
    digits: 0.01 m/s); CAS ≈ EAS (1 + (1 − δ) M²/8), δ = p/p0, leaves out O(M⁴) terms (~1e-5 of CAS)."""
    first = states_of(Upgrader(OLD_LOG).read())[0]
    assert first.h_msl_m == 1000.0 and first.tas_mps == 53.6
    assert first.eas_mps == pytest.approx(53.6 * math.sqrt(1.1117 / 1.2250), abs=0.01)
    delta = isa(1000.0).pressure_pa / P0_PA
    assert first.cas_mps == pytest.approx(first.eas_mps * (1 + (1 - delta) * first.mach**2 / 8), abs=2e-3)
    assert first.cas_mps > first.eas_mps


def close(logged: object, mine: object) -> bool:
    """Equal within 1e-9 relative, field by field (numbers, vectors, nested messages)."""
    if isinstance(logged, msgspec.Struct) and isinstance(mine, msgspec.Struct):
        return close(msgspec.structs.astuple(logged), msgspec.structs.astuple(mine))
    if isinstance(logged, tuple) and isinstance(mine, tuple):
        return len(logged) == len(mine) and all(close(a, b) for a, b in zip(logged, mine, strict=True))
    if isinstance(logged, float) and isinstance(mine, float):
        return mine == pytest.approx(logged, rel=1e-9, abs=1e-12)
    return logged == mine


def test_old_log_resimulates_on_what_it_recorded(tmp_path: Path) -> None:
    """Today's airframe flies the old log's controls to the same States, the upgrade's lat/lon, EAS and
    CAS included (bit for bit at the time of writing; a float's last bits may move with the airframe's
    code, so a first difference within 1e-9 relative passes). So does the log a recorder makes of its
    replay (version 2, forces and moments null)."""
    from recordings.recorder import McapRecorder

    again = tmp_path / "again.mcap"
    with again.open("wb") as stream:
        recorder = McapRecorder(stream, "live")
        for topic, _log, publish, payload in Upgrader(OLD_LOG).read():
            if topic.startswith("flightloop/"):
                recorder.write(topic, payload, publish)
        recorder.close()
    assert Upgrader(again).channels == {}
    for log in (OLD_LOG, again):
        result = resimulate(log)
        assert result.compared == 400
        assert all(close(*pair) for pair in result.differences.values()), result.differences


def test_log_info_and_export_of_old_log(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["log", "info", str(OLD_LOG)]) == 0
    info = capsys.readouterr().out
    assert "upgraded on read: flightloop/live/state: 400 State message(s) from schema version 1 to 2" in info
    assert "forces and moments not recorded (null)" in info
    assert "flightloop/live/state: 400 (100.0/s), State v1 [json]" in info
    assert "flightloop/live/run: 1 (0.2/s), RunInfo v1 [json]" in info
    assert main(["log", "export", str(OLD_LOG), str(tmp_path)]) == 0
    assert "upgraded on read: flightloop/live/state: 400 State" in capsys.readouterr().out
    lines = (tmp_path / "state.csv").read_text().splitlines()
    header = lines[0].split(",")
    assert len(lines) == 401
    for column in ("eas_mps [m/s]", "cas_mps [m/s]", "lat_deg [deg]", "force_aero_body_n.x [N]",
                   "moment_propulsion_body_nm.z [N m]"):  # fmt: skip
        assert column in header
    row = lines[1].split(",")
    assert row[header.index("force_aero_body_n.x [N]")] == "nan"
    assert float(row[header.index("eas_mps [m/s]")]) == pytest.approx(51.06, abs=0.01)
    recovered = tmp_path / "recovered.mcap"  # log recover keeps the old schemas: still upgraded on read
    assert main(["log", "recover", str(OLD_LOG), str(recovered)]) == 0
    recording = load(recovered)
    assert len(recording.upgrades) == 1
    assert np.isnan(recording["state"]["moment_aero_body_nm.y"]).all() and len(recording["state"]) == 400


def test_version_1_of_a_scenario_run_takes_the_scenario_origin(tmp_path: Path, scenario_log: Path) -> None:
    """A current scenario log rewritten as version 1 upgrades to its own States: lat/lon over the
    attached scenario's origin, EAS and CAS, all bit for bit; forces and moments null."""
    old = tmp_path / "v1.mcap"
    rewrite_log(scenario_log, old, as_version_1, state_as_version_1)
    upgrader = Upgrader(old)
    assert upgrader.context.origin_lat_lon_deg == (47.25, 11.35)
    upgraded = states_of(upgrader.read())
    original = states_of(read_messages(scenario_log))
    assert len(upgraded) == len(original) == 100 and upgrader.upgraded == 100
    for mine, theirs in zip(upgraded, original, strict=True):
        assert all(getattr(mine, f) is None for f in FORCES)
        assert msgspec.structs.replace(mine, **{f: getattr(theirs, f) for f in FORCES}) == theirs
    assert "scenario c172-takeoff.toml's origin (47.25, 11.35)" in upgrader.report_lines()[0]


def test_future_and_unknown_versions_give_a_clear_error(
    tmp_path: Path, scenario_log: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    def marked(version: object) -> Callable[[str, dict[str, Any]], dict[str, Any]]:
        return lambda name, schema: {**schema, SCHEMA_VERSION_KEY: version} if name == "State" else schema

    future = tmp_path / "future.mcap"
    rewrite_log(scenario_log, future, marked(3), lambda _t, value: value)
    expected = (
        r"channel flightloop/live/state: State schema version 3 is newer than this flightloop reads "
        r"\(State up to version 2\)"
    )
    for read in (Upgrader, load, load_recorded, resimulate):
        with pytest.raises(RecordingError, match=expected):
            read(str(future))
    capsys.readouterr()
    assert main(["replay", str(future), "--fast", "--bus", f"tcp/127.0.0.1:{free_port()}"]) == 2
    replay = capsys.readouterr()
    assert "State schema version 3 is newer" in replay.err and replay.err.count("\n") == 1
    assert main(["log", "info", str(future)]) == 2  # what the log holds, then the error
    info = capsys.readouterr()
    assert "flightloop/live/state: 100 (500.0/s), State v3 [json]" in info.out
    assert info.err.startswith("flightloop: error: ") and "State schema version 3 is newer" in info.err
    for version, name in ((0, "zero"), ("2", "text")):
        odd = tmp_path / f"{name}.mcap"
        rewrite_log(scenario_log, odd, marked(version), lambda _t, value: value)
        with pytest.raises(RecordingError, match=rf"State schema version {version!r} is unknown"):
            Upgrader(odd)
    unmarked = tmp_path / "unmarked.mcap"

    def fields_unknown(name: str, schema: dict[str, Any]) -> dict[str, Any]:
        return {**as_version_1(name, schema), "properties": {"t_ns": {}}} if name == "State" else schema

    rewrite_log(scenario_log, unmarked, fields_unknown, lambda _t, value: value)
    with pytest.raises(
        RecordingError, match=r"State schema of an unknown version \(this flightloop reads State"
    ):
        Upgrader(unmarked)


def test_current_logs_pass_unchanged(scenario_log: Path) -> None:
    """No channel of a current log is upgraded: replay, load and the schema keep every byte."""
    upgrader = Upgrader(scenario_log)
    assert upgrader.channels == {} and upgrader.report_lines() == []
    recorded = load_recorded(str(scenario_log))
    original = [
        payload for topic, _l, _p, payload in read_messages(scenario_log) if topic.startswith("flightloop/")
    ]
    assert recorded.payloads == original and recorded.upgrades == ()
    with scenario_log.open("rb") as stream:
        summary = make_reader(stream).get_summary()
    assert summary is not None
    state_schema = next(json.loads(s.data) for s in summary.schemas.values() if s.name == "State")
    assert state_schema[SCHEMA_VERSION_KEY] == State.schema_version == 2


def test_a_malformed_old_message_is_passed_on_and_counted(tmp_path: Path) -> None:
    """A version-1 State that does not validate is not dropped: passed as recorded, and counted."""
    bad = tmp_path / "bad.mcap"

    def spoil(topic: str, value: dict[str, Any]) -> dict[str, Any]:
        return {**value, "tas_mps": "fast"} if topic.endswith("/state") and value["seq"] == 7 else value

    rewrite_log(OLD_LOG, bad, lambda _n, schema: schema, spoil)
    recorded = load_recorded(str(bad))
    assert len(recorded.payloads) == len(list(read_messages(OLD_LOG))) - 800  # no Foxglove channels replayed
    (line,) = recorded.upgrades
    assert "399 State message(s) from schema version 1 to 2, 1 not upgradable (passed as recorded" in line
    assert sum(1 for p in recorded.payloads if b'"tas_mps": "fast"' in p) == 1


def test_every_versioned_type_upgrades_from_version_1() -> None:
    """A type whose version goes up gets its upgrade, its earlier fields and its note (module doc)."""
    for message_type in TOPICS.values():
        name = message_type.__name__
        for version in range(1, message_type.schema_version):
            assert (name, version) in UPGRADES and (name, version) in REQUIRED_FIELDS
            assert (name, version) in UPGRADE_NOTES
