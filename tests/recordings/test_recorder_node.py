"""The recorder node, end to end: a real recorder subprocess on a real Zenoh bus writing real MCAP."""

from __future__ import annotations

import json
import signal
import threading
import time
from pathlib import Path

import msgspec
import zenoh
from mcap.reader import make_reader

from recordings.reader import read_messages, read_summary
from simulator import bus
from simulator.messages import (
    RUN_ENDED,
    RUN_STARTED,
    TOPICS,
    Event,
    RunInfo,
    decode,
    encode,
)

RUN = "test"
BLOCK = zenoh.CongestionControl.BLOCK


def _publisher(session: zenoh.Session, topic: str, run: str = RUN) -> zenoh.Publisher:
    return session.declare_publisher(bus.key(run, topic), congestion_control=BLOCK)


def _run_info(seed: int = 7) -> RunInfo:
    return RunInfo(
        t_ns=0,
        seq=0,
        aircraft="c172",
        rate_hz=1000.0,
        dt_ns=1_000_000,
        mode="fast",
        seed=seed,
        version="0.1.0",
        start_wall_ns=time.time_ns(),
        trim_altitude_m=1000.0,
        trim_tas_mps=50.0,
    )


def _finish(process, timeout: float = 60.0) -> tuple[int, str, str]:
    out, err = process.communicate(timeout=timeout)
    return process.returncode, out, err


def test_records_every_message_byte_exact_and_exits_after_run_ended(
    tmp_path: Path, session, start_recorder, state_factory
) -> None:
    out = tmp_path / "run.mcap"
    recorder = start_recorder(out, RUN)
    bus.wait_for_nodes(session, RUN, ["recorder"], timeout_s=20)

    n = 5000
    run_pub, state_pub, events_pub = (_publisher(session, t) for t in ("run", "state", "events"))
    info = encode(_run_info())
    run_pub.put(info)
    events_pub.put(encode(Event(t_ns=0, seq=0, kind=RUN_STARTED)))
    sent = [encode(state_factory(i)) for i in range(n)]
    for payload in sent:
        state_pub.put(payload)
    end_t_ns = n * 1_000_000
    ended = encode(Event(t_ns=end_t_ns, seq=1, kind=RUN_ENDED, text="done"))
    events_pub.put(ended)

    code, stdout, stderr = _finish(recorder)
    assert code == 0, stderr
    assert stdout.strip() == f"recorder: writing {out}"
    assert "0 lost" in stderr and "run ended" in stderr

    # Read back with the mcap library itself.
    with open(out, "rb") as stream:
        reader = make_reader(stream, validate_crcs=True)
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None
        assert summary.chunk_indexes, "file must be chunked"
        assert all(index.compression == "zstd" for index in summary.chunk_indexes)
        everything = {channel.topic: channel for channel in summary.channels.values()}
        # The Foxglove pose channels derived from State, beside the bus topics.
        derived = {
            t: summary.schemas[c.schema_id].name for t, c in everything.items() if t.startswith("foxglove/")
        }
        assert derived == {"foxglove/tf": "foxglove.FrameTransform", "foxglove/pose": "foxglove.PoseInFrame"}
        topics = {t: c for t, c in everything.items() if t not in derived}
        assert set(topics) == {bus.key(RUN, t) for t in ("run", "state", "events")}
        for topic, channel in topics.items():
            assert channel.message_encoding == "json"
            schema = summary.schemas[channel.schema_id]
            message_type = TOPICS[topic.rsplit("/", 1)[-1]]
            assert schema.name == message_type.__name__
            assert schema.encoding == "jsonschema"
            document = json.loads(schema.data)
            assert document["$schema"] == "https://json-schema.org/draft/2020-12/schema"
            assert document["type"] == "object"
            assert set(document["properties"]) == set(message_type.__struct_fields__)
            assert set(document["required"]) <= set(document["properties"])
        states = [
            (message.log_time, message.publish_time, message.sequence, bytes(message.data))
            for _s, channel, message in reader.iter_messages(log_time_order=False)
            if channel.topic == bus.key(RUN, "state")
        ]
        metadata = {record.name: record.metadata for record in reader.iter_metadata()}

    assert len(states) == n
    assert [payload for *_rest, payload in states] == sent
    assert [log_time for log_time, *_rest in states] == [i * 1_000_000 for i in range(n)]
    assert [sequence for _l, _p, sequence, _d in states] == list(range(n))
    publish_times = [publish for _l, publish, _s, _d in states]
    assert publish_times == sorted(publish_times)
    assert abs(publish_times[-1] - time.time_ns()) < 120e9

    assert metadata["flightloop"]["run"] == RUN
    assert metadata["flightloop"]["recorder_version"]
    assert int(metadata["flightloop"]["start_wall_ns"]) <= publish_times[0]
    run_info = metadata["run_info"]
    assert run_info["aircraft"] == "c172" and run_info["seed"] == "7" and run_info["mode"] == "fast"
    assert run_info["rate_hz"] == "1000.0"
    stats = metadata["recorder_stats"]
    assert stats["lost_total"] == "0" and stats["malformed_total"] == "0"
    assert stats[f"{bus.key(RUN, 'state')}.written"] == str(n)

    # The RUN_ENDED event itself is in the log, last, and the minimal reader agrees.
    messages = list(read_messages(out))
    assert messages[-1] == (bus.key(RUN, "events"), end_t_ns, messages[-1][2], ended)
    assert (bus.key(RUN, "run"), 0, messages[0][2], info) in messages
    assert read_summary(out).counts() == {
        bus.key(RUN, "run"): 1,
        bus.key(RUN, "state"): n,
        bus.key(RUN, "events"): 2,
        "foxglove/tf": n,
        "foxglove/pose": n,
    }


def test_sigterm_mid_stream_leaves_a_valid_mcap(
    tmp_path: Path, session, start_recorder, state_factory
) -> None:
    out = tmp_path / "sigterm.mcap"
    recorder = start_recorder(out, RUN)
    bus.wait_for_nodes(session, RUN, ["recorder"], timeout_s=20)
    state_pub = _publisher(session, "state")
    stop = threading.Event()
    sent = [0]

    def publish() -> None:
        while not stop.is_set():
            state_pub.put(encode(state_factory(sent[0])))
            sent[0] += 1
            if sent[0] % 100 == 0:
                time.sleep(0.005)

    publisher = threading.Thread(target=publish)
    publisher.start()
    try:
        deadline = time.monotonic() + 10
        while sent[0] < 2000 and time.monotonic() < deadline:
            time.sleep(0.01)
        recorder.send_signal(signal.SIGTERM)
        code, _out, stderr = _finish(recorder, timeout=30)
    finally:
        stop.set()
        publisher.join()
    assert code == 0, stderr
    assert "SIGTERM" in stderr
    summary = read_summary(out)
    count = summary.counts()[bus.key(RUN, "state")]
    assert 0 < count <= sent[0]
    assert summary.metadata["recorder_stats"]["run_ended"] == "false"
    state_key = bus.key(RUN, "state")
    log_times = [log for t, log, _p, _d in read_messages(out, log_time_order=False) if t == state_key]
    assert log_times == [i * 1_000_000 for i in range(count)]


def test_sigint_also_closes_the_file(tmp_path: Path, session, start_recorder) -> None:
    out = tmp_path / "sigint.mcap"
    recorder = start_recorder(out, RUN)
    bus.wait_for_nodes(session, RUN, ["recorder"], timeout_s=20)
    recorder.send_signal(signal.SIGINT)
    code, _out, stderr = _finish(recorder, timeout=30)
    assert code == 0, stderr
    assert "Traceback" not in stderr
    assert read_summary(out).message_count == 0


def test_seq_gap_is_counted_lost_and_reported(tmp_path: Path, session, start_recorder, state_factory) -> None:
    out = tmp_path / "gap.mcap"
    recorder = start_recorder(out, RUN)
    bus.wait_for_nodes(session, RUN, ["recorder"], timeout_s=20)
    seen_events: list[Event] = []
    listener = session.declare_subscriber(
        bus.key(RUN, "events"), lambda sample: seen_events.append(decode(sample.payload.to_bytes(), Event))
    )
    state_pub, events_pub = _publisher(session, "state"), _publisher(session, "events")
    for i in [*range(100), *range(150, 200), *range(210, 220)]:
        state_pub.put(encode(state_factory(i)))
    time.sleep(0.5)  # let the rate-limited loss report out before the run ends
    events_pub.put(encode(Event(t_ns=220_000_000, seq=0, kind=RUN_ENDED)))
    code, _out, stderr = _finish(recorder)
    listener.undeclare()
    assert code == 0, stderr
    state_key = bus.key(RUN, "state")
    assert f"{state_key}: 160 written, 60 lost, 0 malformed" in stderr
    assert "missing (seq gaps)" in stderr
    stats = read_summary(out).metadata["recorder_stats"]
    assert stats["lost_total"] == "60" and stats[f"{state_key}.lost"] == "60"
    lost_events = [event for event in seen_events if event.kind == "recorder_lost"]
    assert lost_events, seen_events
    assert sum(int(e.text.split()[2]) for e in lost_events) == 60
    # The recorder's own reports are in the log too, and do not count as gaps of the sim's events.
    recorded = [decode(d, Event) for t, _l, _p, d in read_messages(out) if t == bus.key(RUN, "events")]
    assert [e.kind for e in recorded if e.kind == "recorder_lost"] == [e.kind for e in lost_events]
    assert stats[f"{bus.key(RUN, 'events')}.lost"] == "0"


def test_malformed_payloads_are_recorded_counted_and_survived(
    tmp_path: Path, session, start_recorder, state_factory
) -> None:
    out = tmp_path / "malformed.mcap"
    recorder = start_recorder(out, RUN)
    bus.wait_for_nodes(session, RUN, ["recorder"], timeout_s=20)
    state_pub, events_pub = _publisher(session, "state"), _publisher(session, "events")
    other_pub = _publisher(session, "extra/thing")
    bad = [b"not json at all", b'{"seq": 3}', b'{"t_ns": -5, "seq": 1}', b"[1, 2]", b"\xff\xfe", b""]
    good = [encode(state_factory(i)) for i in range(4)]
    state_pub.put(good[0])
    state_pub.put(good[1])
    for payload in bad:
        state_pub.put(payload)
    state_pub.put(good[2])
    state_pub.put(good[3])
    other_pub.put(b'{"t_ns": 1500000, "seq": 0, "anything": true}')
    events_pub.put(b"{broken event")
    events_pub.put(encode(Event(t_ns=4_000_000, seq=1, kind=RUN_ENDED)))
    code, _out, stderr = _finish(recorder)
    assert code == 0, stderr
    assert "Traceback" not in stderr

    state_key = bus.key(RUN, "state")
    recorded = [(log_time, data) for t, log_time, _p, data in read_messages(out, False) if t == state_key]
    assert recorded == [
        (0, good[0]),
        (1_000_000, good[1]),
        *[(1_000_000, payload) for payload in bad],
        (2_000_000, good[2]),
        (3_000_000, good[3]),
    ]
    summary = read_summary(out)
    stats = summary.metadata["recorder_stats"]
    assert stats[f"{state_key}.malformed"] == str(len(bad))
    assert stats[f"{bus.key(RUN, 'events')}.malformed"] == "1"
    assert stats["malformed_total"] == str(len(bad) + 1)
    # An unknown topic is recorded on a schema-less channel and named in the stats.
    extra = summary.channels[bus.key(RUN, "extra/thing")]
    assert extra.schema_name is None and extra.message_count == 1
    assert stats["unknown_topics"] == bus.key(RUN, "extra/thing")
    assert f"{state_key}: 10 written, 0 lost, {len(bad)} malformed" in stderr


def test_duration_limit_closes_the_file(tmp_path: Path, session, start_recorder) -> None:
    out = tmp_path / "duration.mcap"
    started = time.monotonic()
    recorder = start_recorder(out, RUN, "--duration", "1.0")
    code, _stdout, stderr = _finish(recorder, timeout=30)
    assert code == 0, stderr
    assert time.monotonic() - started >= 1.0
    assert "duration" in stderr
    assert read_summary(out).metadata["flightloop"]["run"] == RUN


def test_other_runs_are_not_recorded(tmp_path: Path, session, start_recorder, state_factory) -> None:
    out = tmp_path / "mine.mcap"
    recorder = start_recorder(out, RUN)
    bus.wait_for_nodes(session, RUN, ["recorder"], timeout_s=20)
    _publisher(session, "state", run="other").put(encode(state_factory(0)))
    _publisher(session, "events", run="other").put(encode(Event(t_ns=0, seq=0, kind=RUN_ENDED)))
    _publisher(session, "state").put(encode(state_factory(0)))
    _publisher(session, "events").put(encode(Event(t_ns=0, seq=0, kind=RUN_ENDED)))
    code, _out, stderr = _finish(recorder)
    assert code == 0, stderr
    assert set(read_summary(out).counts()) == {
        bus.key(RUN, "state"),
        bus.key(RUN, "events"),
        "foxglove/tf",
        "foxglove/pose",
    }


def test_unwritable_path_exits_2_with_one_line(tmp_path: Path, start_recorder) -> None:
    for out in (tmp_path / "no" / "such" / "dir" / "x.mcap", tmp_path):
        recorder = start_recorder(out, RUN)
        code, stdout, stderr = _finish(recorder, timeout=30)
        assert code == 2
        assert stdout == ""
        lines = stderr.strip().splitlines()
        assert len(lines) == 1, stderr
        assert lines[0].startswith("recorder: cannot write") and str(out) in lines[0]


def test_bad_run_name_exits_2(tmp_path: Path, start_recorder) -> None:
    code, _out, stderr = _finish(start_recorder(tmp_path / "x.mcap", "bad/run"), timeout=30)
    assert code == 2
    assert len(stderr.strip().splitlines()) == 1 and "bad run name" in stderr


def test_schema_in_file_is_the_generated_one(tmp_path: Path) -> None:
    """The in-process writer registers exactly ``json_schema(cls)`` for each known topic."""
    from recordings.recorder import McapRecorder
    from simulator.messages import json_schema

    out = tmp_path / "direct.mcap"
    with open(out, "wb") as stream:
        recorder = McapRecorder(stream, RUN)
        for topic in TOPICS:
            recorder.write(bus.key(RUN, topic), b'{"t_ns": 1, "seq": 0}', 5)
        recorder.close()
    with open(out, "rb") as stream:
        summary = make_reader(stream).get_summary()
    assert summary is not None
    by_topic = {c.topic: summary.schemas[c.schema_id] for c in summary.channels.values()}
    for topic, message_type in TOPICS.items():
        schema = by_topic[bus.key(RUN, topic)]
        assert json.loads(schema.data) == msgspec.json.decode(msgspec.json.encode(json_schema(message_type)))
