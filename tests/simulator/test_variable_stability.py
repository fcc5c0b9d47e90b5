"""The variable-stability aircraft (simulator/variable_stability.py): α and q fed back to the elevator put
the short period where ``flightloop hq --sp-damping-scale`` puts it, on the full longitudinal model, and
the sim flies that aircraft: its response to an elevator pulse is the degraded linear model's, not the
bare one's (real SimNode, real bus session, fast, 100 Hz)."""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
import pytest
import zenoh
from scipy import signal

from simulator.aircraft import load_aircraft
from simulator.linearise import LinearModel, linearise
from simulator.messages import RunInfo, State
from simulator.sim_node import SimConfig
from simulator.trim import FlightCondition, trim
from simulator.variable_stability import short_period_feedback
from tests.helpers import FLIGHTLOOP, fly_and_collect

AIRCRAFT = ("navion", "c172", "f16")
SCALE = 0.3


def _level(key: str):
    model = load_aircraft(key)
    return model, trim(model, FlightCondition(altitude_m=model.trim_altitude_m, tas_mps=model.trim_tas_mps))


def _closed_loop(lon: LinearModel, k_alpha: float, k_q: float) -> np.ndarray:
    gains = np.zeros((len(lon.inputs), len(lon.states)))
    gains[lon.inputs.index("elevator"), lon.states.index("alpha")] = k_alpha
    gains[lon.inputs.index("elevator"), lon.states.index("q")] = k_q
    return lon.a + lon.b @ gains


def _short_period(a: np.ndarray) -> complex:
    return max((v for v in np.linalg.eigvals(a) if v.imag > 1e-9), key=abs)


@pytest.mark.parametrize("key", AIRCRAFT)
def test_the_feedback_scales_the_short_periods_damping_at_its_frequency(key: str) -> None:
    """Designed on the short-term model (constant speed), checked on the whole longitudinal one, speed
    and phugoid in: measured ζ 0.676 → 0.204 (Navion), 0.633 → 0.190 (C172), 0.452 → 0.136 (F-16, its
    actuator in the loop) for a 0.3 scale, ωn within 0.3 %."""
    model, level = _level(key)
    feedback = short_period_feedback(model, level, SCALE)
    lon = linearise(model, level, "stability").longitudinal()
    bare, degraded = _short_period(lon.a), _short_period(_closed_loop(lon, feedback.k_alpha, feedback.k_q))
    zeta = [-v.real / abs(v) for v in (bare, degraded)]
    print(key, f"ζ {zeta[0]:.3f} -> {zeta[1]:.3f}, ωn {abs(bare):.3f} -> {abs(degraded):.3f} rad/s")
    assert zeta[1] == pytest.approx(SCALE * zeta[0], rel=0.03)
    assert abs(degraded) == pytest.approx(abs(bare), rel=0.01)
    assert abs(feedback.target) == pytest.approx(abs(feedback.bare), rel=1e-9)


def _pulse_run(session: zenoh.Session, tmp_path: Path, key: str) -> tuple[np.ndarray, np.ndarray, list]:
    script = tmp_path / "pulse.toml"
    script.write_text(
        '[[input]]\naxis = "stick_pitch"\nshape = "pulse"\namplitude = 0.1\nwidth_s = 0.2\nat_s = 1.0\n'
    )
    config = SimConfig(
        aircraft=key, rate_hz=100.0, mode="fast", duration_s=8.0, run=f"vs-{key}", pilot=str(script),
        sp_damping_scale=SCALE,
    )  # fmt: skip
    _, got = fly_and_collect(session, config, {"state": State, "run": RunInfo})
    states = got["state"]
    t = np.array([s.t_ns for s in states]) * 1e-9
    return t, np.array([s.omega_body_radps[1] for s in states]), got["run"]


@pytest.mark.parametrize("key", AIRCRAFT)
def test_the_sim_flies_the_degraded_short_period(session: zenoh.Session, tmp_path: Path, key: str) -> None:
    """A 0.1-stick, 0.2 s elevator pulse at 1 s: the sim's pitch rate against the linear longitudinal
    model's with the feedback and without it, fed the pulse. Measured RMS differences over 8 s, per
    peak pitch rate: 1.3 % / 15 % (Navion), 1.8 % / 13 % (C172), 1.3 % / 20 % (F-16); bounds 4 % (the
    nonlinear airframe at 0.1 stick) and 8 %."""
    model, level = _level(key)
    t, q, info = _pulse_run(session, tmp_path, key)
    assert info[0].sp_damping_scale == SCALE
    feedback = short_period_feedback(model, level, SCALE)
    lon = linearise(model, level, "stability").longitudinal()
    pulse = np.where((t >= 1.0) & (t < 1.2), -0.1 * model.elevator_max_rad, 0.0)
    differences = []
    for a in (_closed_loop(lon, feedback.k_alpha, feedback.k_q), lon.a):
        rows = np.eye(len(lon.states))[[lon.states.index("q")]]
        column = lon.b[:, [lon.inputs.index("elevator")]]
        _, linear_q, _ = signal.lsim(signal.StateSpace(a, column, rows, np.zeros((1, 1))), pulse, t)
        differences.append(np.sqrt(np.mean((linear_q - q) ** 2)) / np.max(np.abs(q)))
    print(key, f"RMS difference / peak q: degraded {differences[0]:.3f}, bare {differences[1]:.3f}")
    assert differences[0] < 0.04 and differences[1] > 0.08


def test_a_damping_the_short_period_cannot_have_is_one_line(tmp_path: Path) -> None:
    """The Navion's ζ 0.675 doubled is past 1 (the pair would split into two real roots): refused at
    the start with the figures, exit code 2; out of the option's range: argparse's line; a start on the
    ground (no short period to degrade): refused."""
    cases = (
        ([], "2", "short-period damping 0.675 would become 1.350"),
        ([], "4", "must be 0-3, not 4"),
        (
            ["--scenario", "c172-takeoff"],
            "0.5",
            "designed about a trim in flight; this start moves at 0.0 m/s",
        ),
    )
    for extra, scale, message in cases:
        done = subprocess.run(
            [*FLIGHTLOOP, "fly", "--headless", "--fast", "--duration", "1", "--sp-damping-scale", scale,
             *extra],
            capture_output=True, text=True, timeout=120, cwd=tmp_path,
        )  # fmt: skip
        assert done.returncode == 2 and message in done.stderr and done.stderr.count("\n") == 1, done.stderr
