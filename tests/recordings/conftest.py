"""Fixtures for the recorder tests: real Zenoh sessions on loopback, a real recorder subprocess."""

from __future__ import annotations

import signal
import subprocess
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from simulator.messages import Controls, State
from tests.helpers import FLIGHTLOOP, REPO


@pytest.fixture
def start_recorder(endpoint: str) -> Iterator[Callable[..., subprocess.Popen[str]]]:
    """Start ``flightloop record`` as a subprocess; killed at teardown if still running."""
    started: list[subprocess.Popen[str]] = []

    def start(out: Path | str, run: str = "test", *extra: str) -> subprocess.Popen[str]:
        process = subprocess.Popen(
            [*FLIGHTLOOP, "record", "--bus", endpoint, "--run", run, "--out", str(out), *extra],
            cwd=REPO,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        started.append(process)
        return process

    yield start
    for process in started:
        if process.poll() is None:
            process.send_signal(signal.SIGKILL)
            process.communicate(timeout=10)


def make_state(i: int, dt_ns: int = 1_000_000) -> State:
    """A plausible State at tick ``i`` (values vary with i so payloads differ)."""
    x = float(i)
    return State(
        t_ns=i * dt_ns,
        seq=i,
        aircraft="c172",
        position_ned_m=(50.0 * x * 1e-3, 0.1 * x, -1000.0),
        lat_deg=0.0,
        lon_deg=0.0,
        h_msl_m=1000.0 + 1e-3 * x,
        v_ned_mps=(50.0, 0.0, -0.01 * (i % 7)),
        v_body_mps=(49.9, 0.1, 2.0),
        q_body_to_ned=(1.0, 0.0, 0.0, 0.0),
        euler_rad=(0.0, 0.04, 0.0),
        omega_body_radps=(0.0, 1e-4 * (i % 13), 0.0),
        specific_force_body_mps2=(0.2, 0.0, -9.81),
        force_aero_body_n=(0.0, 0.0, 0.0),
        moment_aero_body_nm=(0.0, 0.0, 0.0),
        force_propulsion_body_n=(0.0, 0.0, 0.0),
        moment_propulsion_body_nm=(0.0, 0.0, 0.0),
        alpha_rad=0.04,
        beta_rad=0.0,
        tas_mps=50.0,
        eas_mps=47.8,
        cas_mps=47.9,
        mach=0.15,
        qbar_pa=1400.0,
        controls=Controls(elevator_rad=-0.02, aileron_rad=0.0, rudder_rad=0.0, throttle=0.6),
    )


@pytest.fixture
def state_factory() -> Callable[..., State]:
    return make_state
