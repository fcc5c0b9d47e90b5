"""Crash safety (SIGKILL -> recover keeps all but <= 1 s), recovery of cut files, file rotation."""

from __future__ import annotations

import signal
import subprocess
import time
from pathlib import Path

import pytest
import zenoh

from recordings.reader import RecordingError, read_messages, read_summary
from recordings.recorder import McapRecorder
from recordings.recover import recover
from simulator import bus
from simulator.messages import RUN_ENDED, Event, encode
from tests.helpers import FLIGHTLOOP, REPO

RUN = "crash"
STATE = bus.key(RUN, "state")


def _publish_paced(
    session: zenoh.Session, run: str, state_factory, seconds: float, rate_hz: float = 1000.0
) -> list[bytes]:
    """Publish States of ``run`` in real time at ``rate_hz`` (t_ns = the wall time since the first one)."""
    state_key = bus.key(run, "state")
    publisher = session.declare_publisher(state_key, congestion_control=zenoh.CongestionControl.BLOCK)
    dt_ns = round(1e9 / rate_hz)
    sent = []
    start = time.perf_counter()
    i = 0
    while time.perf_counter() - start < seconds:
        due = start + i / rate_hz
        if time.perf_counter() < due:
            time.sleep(max(0.0, due - time.perf_counter()))
        payload = encode(state_factory(i, dt_ns))
        publisher.put(payload)
        sent.append(payload)
        i += 1
    return sent


def test_sigkill_then_recover_loses_at_most_one_second(
    tmp_path: Path, session, start_recorder, state_factory
):
    """Three kills mid-stream at 1 kHz: each recovery is an exact prefix ending < 1 s before the kill.

    The bound: the recorder closes a chunk every 0.5 s of wall time, so what can be lost is the open
    chunk (< 0.5 s) and the writer's backlog; 1 s is the issue's requirement.
    """
    losses = []
    for attempt in range(3):
        out = tmp_path / f"killed{attempt}.mcap"
        run = f"{RUN}{attempt}"  # a run of its own: the killed recorder's token may linger a while
        recorder = start_recorder(out, run)
        bus.wait_for_nodes(session, run, ["recorder"], timeout_s=20)
        sent = _publish_paced(session, run, state_factory, seconds=1.6 + 0.3 * attempt)
        recorder.send_signal(signal.SIGKILL)
        recorder.communicate(timeout=10)
        with pytest.raises(RecordingError, match="truncated"):
            read_summary(out)
        report = recover(out, tmp_path / f"recovered{attempt}.mcap")
        assert not report.complete
        kept = [d for t, _l, _p, d in read_messages(report.out, False) if t == bus.key(run, "state")]
        assert kept == sent[: len(kept)], "recovery must keep an exact prefix, byte for byte"
        loss_s = (len(sent) - len(kept)) / 1000.0
        losses.append(loss_s)
        assert loss_s <= 1.0
        meta = read_summary(report.out).metadata
        assert meta["flightloop"]["run"] == run and meta["recovery"]["messages"] == str(report.messages)
    print(f"SIGKILL losses at 1 kHz: {', '.join(f'{s:.3f} s' for s in losses)}; worst {max(losses):.3f} s")


def _write(path: Path, state_factory, n: int) -> list[bytes]:
    payloads = [encode(state_factory(i)) for i in range(n)]
    with open(path, "wb") as stream:
        recorder = McapRecorder(stream, RUN, foxglove=False)
        for i, payload in enumerate(payloads):
            recorder.write(STATE, payload, i)
        recorder.close()
    return payloads


def test_recover_a_cut_file_keeps_whole_chunks(tmp_path: Path, state_factory) -> None:
    path = tmp_path / "whole.mcap"
    payloads = _write(path, state_factory, 6000)  # several 1 MiB chunks
    data = path.read_bytes()
    report = recover(path, tmp_path / "same.mcap")
    assert report.complete and report.messages == len(payloads)
    assert [d for _t, _l, _p, d in read_messages(report.out)] == payloads
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: int(len(data) * 0.7)])
    report = recover(cut, tmp_path / "from_cut.mcap")
    kept = [d for _t, _l, _p, d in read_messages(report.out)]
    assert 0 < len(kept) < len(payloads) and kept == payloads[: len(kept)]
    assert report.bytes_unreadable > 0 and report.chunks_kept >= 1


def test_recover_refuses_what_is_not_mcap(tmp_path: Path) -> None:
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"hello, not mcap" * 10)
    with pytest.raises(RecordingError, match="not an MCAP file") as info:
        recover(junk, tmp_path / "out.mcap")
    assert str(junk) in str(info.value)
    with pytest.raises(RecordingError, match="no such recording"):
        recover(tmp_path / "absent.mcap", tmp_path / "out.mcap")


def test_recover_refuses_a_file_of_which_nothing_can_be_read(tmp_path: Path, state_factory) -> None:
    """The magic intact, the header garbled after it: not one message; an error, no empty output."""
    path = tmp_path / "garbled.mcap"
    _write(path, state_factory, 100)
    data = bytearray(path.read_bytes())
    data[8:64] = b"\xff" * 56
    path.write_bytes(bytes(data))
    with pytest.raises(RecordingError, match="not one message could be read") as info:
        recover(path, tmp_path / "out.mcap")
    assert str(path) in str(info.value)
    assert not (tmp_path / "out.mcap").exists()


def test_log_recover_command(tmp_path: Path, state_factory) -> None:
    path = tmp_path / "r.mcap"
    _write(path, state_factory, 3000)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    result = subprocess.run(
        [*FLIGHTLOOP, "log", "recover", str(path), str(tmp_path / "ok.mcap")],
        cwd=REPO, capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert "recovered" in result.stdout and "cut off" in result.stdout
    assert read_summary(tmp_path / "ok.mcap").message_count > 0


def test_split_size_rotates_into_sorted_complete_files(
    tmp_path: Path, session, start_recorder, state_factory
) -> None:
    out = tmp_path / "split.mcap"
    recorder = start_recorder(out, RUN, "--split-size", "0.2", "--no-foxglove")
    bus.wait_for_nodes(session, RUN, ["recorder"], timeout_s=20)
    publisher = session.declare_publisher(STATE, congestion_control=zenoh.CongestionControl.BLOCK)
    sent = [encode(state_factory(i)) for i in range(12000)]
    for payload in sent:
        publisher.put(payload)
    session.put(
        bus.key(RUN, "events"), encode(Event(t_ns=12_000_000_000, seq=0, kind=RUN_ENDED)),
        congestion_control=zenoh.CongestionControl.BLOCK,
    )  # fmt: skip
    _out, stderr = recorder.communicate(timeout=60)
    assert recorder.returncode == 0, stderr
    parts = sorted(tmp_path.glob("split-*.mcap"))
    assert len(parts) >= 2 and parts[0].name == "split-0000.mcap"
    got = []
    for index, part in enumerate(parts):
        summary = read_summary(part)  # each part is a complete MCAP
        assert summary.metadata["flightloop"]["part"] == str(index)
        got += [d for t, _l, _p, d in read_messages(part, log_time_order=False) if t == STATE]
    assert got == sent
