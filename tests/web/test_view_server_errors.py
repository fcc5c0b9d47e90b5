"""A 3D view that cannot listen ends at once: one line on stderr, exit code 2, no traceback, no hang.

Real ``flightloop view`` / ``flightloop fly`` processes on a real bus; the port in use is a socket this
test listens on. (viser alone hangs for good when its server thread dies on a bad port or address, and
quietly moves to the next port when the one asked for is taken.)
"""

from __future__ import annotations

import os
import socket
import subprocess
from collections.abc import Iterator

import pytest
from viewer_harness import ViewerProcess

from simulator.bus import ListenError
from tests.helpers import FLIGHTLOOP, REPO, free_port
from web.viewer import check_can_serve

TIMEOUT_S = 20.0
"""Wall time a failing process gets before the test calls it hung (it takes ~2 s)."""

NOT_LOCAL = "192.0.2.1"
"""An address of TEST-NET-1 (RFC 5737): never one of this machine's."""


def _flightloop(arguments: list[str]) -> subprocess.CompletedProcess[str]:
    """Run ``flightloop`` with ``arguments``; the test fails (and the process is killed) if it hangs."""
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", PYTHONUNBUFFERED="1")
    env.pop("FLIGHTLOOP_DEBUG", None)
    try:
        return subprocess.run(
            [*FLIGHTLOOP, *arguments], cwd=REPO, env=env, capture_output=True, text=True, timeout=TIMEOUT_S
        )
    except subprocess.TimeoutExpired as hung:
        pytest.fail(f"flightloop {' '.join(arguments)} still running after {TIMEOUT_S} s: {hung.stderr!r}")


def _assert_one_line_error(result: subprocess.CompletedProcess[str], where: str, reason: str) -> None:
    assert result.returncode == 2, (result.returncode, result.stdout, result.stderr)
    assert "Traceback" not in result.stderr
    assert result.stderr.splitlines() == [
        f"flightloop: error: cannot serve the 3D view on {where}: {reason}"
    ], result.stderr
    assert "viewer: http" not in result.stdout


@pytest.fixture
def port_in_use() -> Iterator[int]:
    """A loopback TCP port that this test listens on."""
    with socket.socket() as listener:
        listener.bind(("127.0.0.1", 0))
        listener.listen()
        yield listener.getsockname()[1]


def _view(endpoint: str, host: str, port: int) -> subprocess.CompletedProcess[str]:
    return _flightloop(["view", "--bus", endpoint, "--run", "bad_view", "--host", host, "--port", str(port)])


def test_view_on_a_port_in_use_is_an_error(endpoint: str, port_in_use: int) -> None:
    result = _view(endpoint, "127.0.0.1", port_in_use)
    _assert_one_line_error(result, f"127.0.0.1:{port_in_use}", "Address already in use")


@pytest.mark.parametrize(
    ("option", "value", "reason"),
    [
        ("--port", "70000", "must be a port 0-65535"),
        ("--port", "-1", "must be a port 0-65535"),
        ("--cockpit-port", "65536", "must be a port 0-65535"),
        ("--fps", "0", "must be 1..60 updates per second"),
        ("--fps", "100", "must be 1..60 updates per second"),
    ],
)
def test_view_options_out_of_range_are_refused_by_the_option(
    endpoint: str, option: str, value: str, reason: str
) -> None:
    """Refused as the options are read (the port once only when viser bound it, the frame rate clamped
    to 1..60 without a word)."""
    result = _flightloop(["view", "--bus", endpoint, "--run", "bad_view", option, value])
    assert result.returncode == 2, (result.returncode, result.stdout, result.stderr)
    assert result.stderr.splitlines() == [
        f"flightloop view: error: argument {option}: {reason}, got '{value}' (see flightloop view --help)"
    ], result.stderr


def test_the_server_check_refuses_a_port_out_of_range() -> None:
    with pytest.raises(ListenError) as error:
        check_can_serve("127.0.0.1", 70000)
    assert str(error.value) == "cannot serve the 3D view on 127.0.0.1:70000: port must be 0-65535"


def test_view_on_an_address_not_this_machines_is_an_error(endpoint: str) -> None:
    port = free_port()
    result = _view(endpoint, NOT_LOCAL, port)
    _assert_one_line_error(result, f"{NOT_LOCAL}:{port}", "Cannot assign requested address")


def test_view_on_a_free_port_serves_there(viewer_process: ViewerProcess) -> None:
    """The checks let a good address through: the viewer prints its URL, and SIGTERM stops it (0)."""
    assert viewer_process.url.startswith("http://127.0.0.1:")
    viewer_process.process.terminate()
    assert viewer_process.process.wait(timeout=10.0) == 0


def test_fly_whose_viewer_cannot_listen_stops_before_flying(endpoint: str) -> None:
    port = free_port()
    arguments = ["fly", "--bus", endpoint, "--run", "bad_fly", "--fast", "--duration", "1"]
    result = _flightloop([*arguments, "--host", NOT_LOCAL, "--port", str(port)])
    assert result.returncode == 2, (result.returncode, result.stdout, result.stderr)
    assert "Traceback" not in result.stderr
    assert result.stderr.splitlines() == [  # checked before any node starts: one line
        f"flightloop: error: cannot serve the 3D view on {NOT_LOCAL}:{port}: Cannot assign requested address",
    ], result.stderr
    assert "flying" not in result.stdout
    assert "autopilot designed" not in result.stdout
