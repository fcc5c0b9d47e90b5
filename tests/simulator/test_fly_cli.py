"""``flightloop fly`` end to end: real processes, a real Zenoh bus on loopback, real MCAP files."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import time
from pathlib import Path

import pytest
from mcap.reader import make_reader

from simulator import messages
from tests.helpers import FLIGHTLOOP, REPO

STEP_NS = 2_000_000  # 500 Hz


def fly(*args: str, timeout: float = 120.0) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [*FLIGHTLOOP, "fly", *args], cwd=REPO, capture_output=True, text=True, timeout=timeout
    )


def read_log(path: Path) -> dict[str, list[tuple[int, bytes]]]:
    """Topic -> [(log_time, payload)] of an MCAP file, read with the mcap library."""
    topics: dict[str, list[tuple[int, bytes]]] = {}
    with path.open("rb") as stream:
        for _schema, channel, message in make_reader(stream).iter_messages():
            topics.setdefault(channel.topic.rsplit("/", 1)[-1], []).append((message.log_time, message.data))
    return topics


@pytest.mark.parametrize(
    ("args", "complaint"),
    [
        (["--aircraft", "concorde"], "unknown aircraft 'concorde'"),
        (["--rate", "10"], "outside 50-2000 Hz"),
        (["--rate", "fast"], "not a rate"),
        (["--duration", "-1"], "positive number of seconds"),
        (["--record", "/nonexistent-dir/out.mcap"], "does not exist"),
        (["--run", "bad/name"], "bad run name"),
        (["--control-delay", "1.5"], "--control-delay: must be 0-1 s, not 1.5"),
        (["--record", "/proc/out.mcap"], "cannot record to /proc/out.mcap: No such file or directory"),
        (["--wind=1e9,0,0"], "wind 1e9,0,0 is 1e+09 m/s; at most 150 m/s"),
    ],
)
def test_bad_options_give_one_line_error_and_nonzero_exit(args: list[str], complaint: str) -> None:
    result = fly("--headless", "--fast", "--duration", "1", *args, timeout=60)
    assert result.returncode != 0
    assert complaint in result.stderr
    assert "Traceback" not in result.stderr
    last_lines = [line for line in result.stderr.splitlines() if "error" in line]
    assert len(last_lines) == 1, result.stderr


def test_a_reader_that_goes_away_ends_the_command_quietly() -> None:
    """``flightloop modes navion | head -1``: the reader has gone when the command writes (here a pipe
    whose reading end is closed before it starts); the command stops with 141 (a tool stopped by
    SIGPIPE) and says nothing, where it printed "flightloop: error: [Errno 32] Broken pipe"."""
    read_end, write_end = os.pipe()
    os.close(read_end)
    try:
        writer = subprocess.run(
            [*FLIGHTLOOP, "modes", "navion"], stdout=write_end, stderr=subprocess.PIPE, text=True,
            timeout=120, check=False,
        )  # fmt: skip
    finally:
        os.close(write_end)
    assert writer.returncode == 141, writer.stderr
    assert writer.stderr == ""


def test_sixty_second_fast_headless_flight_leaves_30000_states_on_exact_ticks(
    tmp_path: Path, endpoint: str
) -> None:
    out = tmp_path / "out.mcap"
    result = fly("--headless", "--fast", "--duration", "60", "--record", str(out), "--bus", endpoint)
    assert result.returncode == 0, result.stderr
    log = read_log(out)
    states = log["state"]
    assert len(states) == 30_000
    decoded = [messages.decode(payload, messages.State) for _, payload in states]
    assert [s.seq for s in decoded] == list(range(30_000))
    assert all(s.t_ns == k * STEP_NS for k, s in enumerate(decoded))
    assert all(log_time == s.t_ns for (log_time, _), s in zip(states, decoded, strict=True))
    # It flew: 60 s at the Navion's trim speed covers ~3 km, holding altitude.
    first, last = decoded[0], decoded[-1]
    assert last.position_ned_m[0] - first.position_ned_m[0] > 2500.0
    assert abs(last.h_msl_m - first.h_msl_m) < 5.0
    events = [messages.decode(p, messages.Event) for _, p in log["events"]]
    assert events[0].kind == messages.RUN_STARTED and events[-1].kind == messages.RUN_ENDED
    assert len(log["run"]) == 1
    assert messages.decode(log["run"][0][1], messages.RunInfo).dt_ns == STEP_NS
    assert len(log["loop"]) >= 60 * 10  # loop figures at 10 Hz of sim time


def test_sigterm_stops_fly_cleanly_with_a_valid_mcap(tmp_path: Path, endpoint: str) -> None:
    out = tmp_path / "rt.mcap"
    process = subprocess.Popen(
        [*FLIGHTLOOP, "fly", "--headless", "--record", str(out), "--bus", endpoint],
        cwd=REPO,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.monotonic() + 60
        assert process.stdout is not None
        for line in process.stdout:
            if "flying" in line or time.monotonic() > deadline:
                break
        time.sleep(1.5)
        process.send_signal(signal.SIGTERM)
        stdout, stderr = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 0, stderr
    assert "stopped on request" in stdout
    log = read_log(out)
    states = [messages.decode(p, messages.State) for _, p in log["state"]]
    assert len(states) > 300  # ~1.5 s at 500 Hz, in real time
    assert [s.seq for s in states] == list(range(len(states)))
    assert messages.decode(log["events"][-1][1], messages.Event).kind == messages.RUN_ENDED


@pytest.mark.parametrize("mode", ["realtime", "fast"])
def test_a_subscriber_in_another_process_receives_every_state_in_order(endpoint: str, mode: str) -> None:
    run = f"probe-{mode}"
    probe = subprocess.Popen(
        [*FLIGHTLOOP[:1], "-m", "tests.helpers.state_probe", endpoint, run],
        cwd=REPO,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        duration = "2" if mode == "realtime" else "20"
        extra = ["--fast"] if mode == "fast" else []
        result = fly(
            "--headless",
            *extra,
            "--duration",
            duration,
            "--bus",
            endpoint,
            "--run",
            run,
            "--wait-for",
            "probe",
        )
        assert result.returncode == 0, result.stderr
        stdout, stderr = probe.communicate(timeout=60)
    finally:
        if probe.poll() is None:
            probe.kill()
    received = json.loads(stdout)
    expected = round(float(duration) * 500)
    assert received["ended"], stderr
    assert received["seq"] == list(range(expected))
    assert received["t_ns"] == [k * STEP_NS for k in range(expected)]
