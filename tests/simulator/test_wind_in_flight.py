"""Wind and turbulence in flight: the airframe flies in the air's motion (steady wind, 1 − cos gust,
MIL-F-8785C turbulence through the sim node on a real bus)."""

from __future__ import annotations

import math
import subprocess
import threading
import uuid
from pathlib import Path

import pytest
import zenoh
from helpers import FLIGHTLOOP, REPO

from recordings.reader import read_messages
from simulator import airframe, bus, messages
from simulator.aircraft import load_aircraft
from simulator.airframe import AirMotion
from simulator.messages import State
from simulator.rigid_body import rotate_ned_to_body
from simulator.sim_node import SimConfig, SimNode
from simulator.trim import trim_straight_level
from simulator.wind import OneMinusCosineGust

NAVION = load_aircraft("navion")
TRIM = trim_straight_level(NAVION)
DT_S = 0.01


def test_still_air_is_the_default() -> None:
    x, c = TRIM.state, TRIM.controls
    assert airframe.step(NAVION, x, c, DT_S) == airframe.step(NAVION, x, c, DT_S, AirMotion())
    assert airframe.outputs(NAVION, x, c) == airframe.outputs(NAVION, x, c, AirMotion())


@pytest.mark.parametrize("name", ["navion", "f16"])
def test_steady_headwind_changes_ground_speed_only(name: str) -> None:
    """A 10 m/s wind from the north (air moving south) on a trimmed aircraft heading north: fly the
    trim's air-relative state 20 s; airspeed, α and attitude stay at trim and the ground speed is W
    lower. Tolerances: the trim residual (< 1e-6 SI) integrated over 20 s, 1e-5 m/s and 1e-6 rad."""
    model = load_aircraft(name)
    trim = trim_straight_level(model)
    wind_mps = 10.0
    air = AirMotion(wind_ned_mps=(-wind_mps, 0.0, 0.0))
    q = trim.state[6:10]
    w_body = rotate_ned_to_body(q, air.wind_ned_mps)
    x = list(trim.state)
    x[3:6] = [trim.state[3 + i] + w_body[i] for i in range(3)]
    x = tuple(x)
    still = airframe.outputs(model, trim.state, trim.controls)
    for _ in range(round(20.0 / DT_S)):
        x = airframe.step(model, x, trim.controls, DT_S, air)
    out = airframe.outputs(model, x, trim.controls, air)
    assert out.tas_mps == pytest.approx(still.tas_mps, abs=1e-5)
    assert out.alpha_rad == pytest.approx(still.alpha_rad, abs=1e-6)
    assert out.euler_rad == pytest.approx(still.euler_rad, abs=1e-6)
    assert math.hypot(*out.v_ned_mps[:2]) == pytest.approx(still.tas_mps - wind_mps, abs=1e-5)
    assert x[0] == pytest.approx(20.0 * (still.tas_mps - wind_mps), rel=1e-6)


def test_vertical_one_minus_cosine_gust_gives_alpha_increment_w_over_v() -> None:
    """A 2 m/s upward gust rising over 20 ms onto the trimmed Navion: right after the rise the air-
    relative α has grown by atan-wise w/V; 2 % tolerance for the aircraft's own response (heave and
    pitch) in those 20 ms and the small-angle form."""
    gust_mps, v = 2.0, TRIM.state[3]
    gust = OneMinusCosineGust(amplitude_ned_mps=(0.0, 0.0, -gust_mps), start_s=0.1, rise_s=0.02)
    dt_s = 0.002
    x = TRIM.state
    alpha0 = airframe.outputs(NAVION, x, TRIM.controls).alpha_rad
    for tick in range(round(0.12 / dt_s)):
        air = AirMotion(gust.velocity_ned_mps(tick * dt_s, -x[2]))
        x = airframe.step(NAVION, x, TRIM.controls, dt_s, air)
    air = AirMotion(gust.velocity_ned_mps(0.12, -x[2]))
    d_alpha = airframe.outputs(NAVION, x, TRIM.controls, air).alpha_rad - alpha0
    assert d_alpha == pytest.approx(gust_mps / math.hypot(*TRIM.state[3:6]), rel=0.02)
    assert d_alpha > 0.9 * gust_mps / v
    # and the aircraft answers: it is pushed upward (negative w rate relative to trim)
    assert airframe.derivatives(NAVION, x, TRIM.controls, air)[5] < -1.0


def _fly(session: zenoh.Session, seed: int, turbulence: str) -> list[State]:
    run = f"wind-{uuid.uuid4().hex[:8]}"
    states: list[State] = []
    sub = session.declare_subscriber(
        bus.key(run, "state"), lambda s: states.append(messages.decode(s.payload.to_bytes(), State))
    )
    config = SimConfig(run=run, mode="fast", duration_s=20.0, rate_hz=100.0, seed=seed, turbulence=turbulence)
    node = SimNode(config, session)
    node.run(threading.Event())
    node.close()
    sub.undeclare()
    return states


def test_moderate_turbulence_is_repeatable_and_seeded(session: zenoh.Session) -> None:
    """Two 20 s flights in moderate Dryden turbulence with the same seed log the same states bit for
    bit; another seed flies differently; still air holds the trim."""
    first = _fly(session, 7, "moderate")
    again = _fly(session, 7, "moderate")
    other = _fly(session, 8, "moderate")
    calm = _fly(session, 7, "none")
    assert len(first) == len(again) == 2000
    assert [messages.encode(s) for s in first] == [messages.encode(s) for s in again]
    assert first[-1].position_ned_m != other[-1].position_ned_m
    alpha = [s.alpha_rad for s in first]
    spread = max(alpha) - min(alpha)
    assert spread > 0.01  # moderate turbulence at 1000 m: σw ≈ 2.7 m/s on V ≈ 54 m/s, α moves by degrees
    assert max(abs(s.alpha_rad - calm[0].alpha_rad) for s in calm) < 1e-6


def _fly_logged(tmp_path: Path, endpoint: str, *extra: str) -> list[State]:
    out = tmp_path / f"wind-{uuid.uuid4().hex[:8]}.mcap"
    args = [
        "--headless",
        "--fast",
        "--duration",
        "2",
        "--rate",
        "100",
        "--bus",
        endpoint,
        "--record",
        str(out),
    ]
    done = subprocess.run(
        [*FLIGHTLOOP, "fly", *args, *extra], cwd=REPO, capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stderr
    return [
        messages.decode(data, State) for topic, _t, _p, data in read_messages(out) if topic.endswith("/state")
    ]


def test_fly_command_takes_wind_and_turbulence(tmp_path: Path, endpoint: str) -> None:
    """``flightloop fly --wind N,E,D --turbulence SEVERITY`` reaches the sim: the run starts trimmed
    relative to the air, so with a 10 m/s wind from the north the first tick's airspeed is the still-air
    trim's and its ground speed 10 m/s less (exactly); light turbulence moves the airspeed; a malformed
    wind is a one-line error with exit code 2."""
    windy = _fly_logged(tmp_path, endpoint, "--wind=-10,0,0")
    assert len(windy) == 200
    assert windy[0].tas_mps == pytest.approx(math.hypot(*TRIM.state[3:6]), abs=1e-9)
    calm_north_mps = airframe.outputs(NAVION, TRIM.state, TRIM.controls).v_ned_mps[0]
    assert windy[0].v_ned_mps[0] == pytest.approx(calm_north_mps - 10.0, abs=1e-9)
    gusty = _fly_logged(tmp_path, endpoint, "--wind=-10,0,0", "--turbulence", "light")
    assert abs(gusty[0].tas_mps - windy[0].tas_mps) > 1e-6
    bad = subprocess.run(
        [*FLIGHTLOOP, "fly", "--headless", "--fast", "--duration", "1", "--wind", "10,0"],
        cwd=REPO, capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert bad.returncode == 2
    assert "wind must be three finite numbers" in bad.stderr
    assert "Traceback" not in bad.stderr
