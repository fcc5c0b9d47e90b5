"""The minimal reader: reads real MCAP files back, and names the file in every error."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from recordings.reader import RecordingError, read_messages, read_summary
from recordings.recorder import McapRecorder
from simulator import bus
from simulator.messages import RUN_ENDED, Event, encode

RUN = "reader"


def _write_recording(path: Path, state_factory, n: int = 3000) -> list[bytes]:
    """Write a real recording (several zstd chunks) with the recorder's writer, without a bus."""
    payloads = [encode(state_factory(i)) for i in range(n)]
    with open(path, "wb") as stream:
        recorder = McapRecorder(stream, RUN, foxglove=False)
        for i, payload in enumerate(payloads):
            recorder.write(bus.key(RUN, "state"), payload, 1_000 + i)
        recorder.write(bus.key(RUN, "events"), encode(Event(t_ns=n * 1_000_000, seq=0, kind=RUN_ENDED)), 0)
        recorder.close()
    return payloads


def test_reads_back_what_was_written(tmp_path: Path, state_factory) -> None:
    path = tmp_path / "good.mcap"
    payloads = _write_recording(path, state_factory)
    messages = list(read_messages(path))
    assert [data for topic, _l, _p, data in messages if topic == bus.key(RUN, "state")] == payloads
    assert [(log, pub) for _t, log, pub, _d in messages[:2]] == [(0, 1_000), (1_000_000, 1_001)]
    summary = read_summary(path)
    assert summary.counts() == {bus.key(RUN, "state"): len(payloads), bus.key(RUN, "events"): 1}
    assert summary.channels[bus.key(RUN, "state")].schema_name == "State"
    assert summary.metadata["flightloop"]["run"] == RUN
    assert summary.metadata["recorder_stats"]["written_total"] == str(len(payloads) + 1)
    assert summary.start_log_time_ns == 0 and summary.end_log_time_ns == len(payloads) * 1_000_000


def _expect_error(path: Path, match: str) -> None:
    with pytest.raises(RecordingError, match=match) as info:
        list(read_messages(path))
    assert str(path) in str(info.value)
    with pytest.raises(RecordingError) as info:
        read_summary(path)
    assert str(path) in str(info.value)
    assert isinstance(info.value, ValueError)


def test_missing_file(tmp_path: Path) -> None:
    _expect_error(tmp_path / "absent.mcap", "no such recording")


def test_empty_file(tmp_path: Path) -> None:
    path = tmp_path / "empty.mcap"
    path.write_bytes(b"")
    _expect_error(path, "not an MCAP file")


def test_random_bytes(tmp_path: Path) -> None:
    path = tmp_path / "random.mcap"
    path.write_bytes(os.urandom(100_000))
    _expect_error(path, "not an MCAP file")


@pytest.mark.parametrize("keep", [0.1, 0.5, 0.9, 0.999])
def test_truncated_file(tmp_path: Path, state_factory, keep: float) -> None:
    path = tmp_path / "truncated.mcap"
    _write_recording(path, state_factory)
    data = path.read_bytes()
    path.write_bytes(data[: int(len(data) * keep)])
    _expect_error(path, "truncated")


def _middle_of_a_chunk(data: bytes) -> int:
    """The offset of the middle of the first Chunk record (opcode 0x06) from a third of the file on."""
    position = 8  # after the magic; each record is opcode (1 byte), length (8 bytes), body
    while True:
        opcode, length = data[position], int.from_bytes(data[position + 1 : position + 9], "little")
        if opcode == 0x06 and position >= len(data) // 3:
            return position + 9 + length // 2
        position += 9 + length


def test_corrupt_chunk(tmp_path: Path, state_factory) -> None:
    """Bytes flipped inside a compressed chunk: the CRC or the decompressor catches it."""
    path = tmp_path / "corrupt.mcap"
    _write_recording(path, state_factory)
    data = bytearray(path.read_bytes())
    middle = _middle_of_a_chunk(data)
    data[middle : middle + 64] = bytes(b ^ 0x5A for b in data[middle : middle + 64])
    path.write_bytes(bytes(data))
    with pytest.raises(RecordingError, match="corrupt") as info:
        list(read_messages(path))
    assert str(path) in str(info.value)


def test_corrupt_summary(tmp_path: Path, state_factory) -> None:
    path = tmp_path / "corrupt_summary.mcap"
    _write_recording(path, state_factory)
    data = bytearray(path.read_bytes())
    # Footer = opcode, length, summary_start, summary_offset_start, summary_crc; then the magic.
    footer = len(data) - 8 - 29
    data[footer + 9 : footer + 17] = (len(data) * 3).to_bytes(8, "little")
    path.write_bytes(bytes(data))
    _expect_error(path, "corrupt")
