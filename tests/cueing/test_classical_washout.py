"""Classical washout: a sustained surge acceleration gives onset cue, washout and rate-limited tilt."""

from __future__ import annotations

import numpy as np
import pytest

from cueing.platform import GRAVITY_MPS2
from cueing.washout import ClassicalParameters, ClassicalWashout, head_specific_force

DT_S = 0.01


def surge_step(algorithm: ClassicalWashout, surge_mps2: float, duration_s: float):
    """Run a surge specific-force step (from t = 1 s) through the algorithm; the pose commands."""
    state = algorithm.initial_state()
    commands = []
    for k in range(round(duration_s / DT_S)):
        fx = surge_mps2 if k * DT_S >= 1.0 else 0.0
        commands.append(algorithm.step(state, [fx, 0.0, -GRAVITY_MPS2], np.zeros(3), DT_S))
    return commands


def test_sustained_surge_gives_onset_washout_and_rate_limited_tilt() -> None:
    params = ClassicalParameters()
    commands = surge_step(ClassicalWashout(params), 2.0, 80.0)
    t = np.arange(len(commands)) * DT_S
    x = np.array([c.position_m[0] for c in commands])
    ax = np.array([c.acceleration_mps2[0] for c in commands])
    pitch = np.array([c.attitude_rad[1] for c in commands])
    pitch_rate = np.array([c.euler_rate_radps[1] for c in commands])
    scaled = params.specific_force_scale[0] * 2.0

    onset = (t >= 1.0) & (t < 1.5)
    assert ax[onset].max() > 0.5 * scaled, "onset: the platform accelerates forward at once"
    assert x[(t > 1.0) & (t < 4.0)].max() > 0.01, "onset: it moves forward"
    assert abs(x[-1]) < 1e-3 and abs(commands[-1].velocity_mps[0]) < 1e-3, "washed out to neutral"
    # tilt: never faster than the 3 deg/s limit (Groen & Bles), toward θ = asin(f/g)
    assert np.abs(np.diff(pitch)).max() / DT_S <= params.tilt_rate_limit_radps * (1 + 1e-9)
    assert np.abs(pitch_rate).max() <= params.tilt_rate_limit_radps * (1 + 1e-9)
    target = np.arcsin(scaled / GRAVITY_MPS2)
    assert pitch[-1] == pytest.approx(target, rel=1e-3)
    time_to_90pct = t[np.argmax(pitch >= 0.9 * target)] - 1.0
    # at the rate limit from the step the surge starts (the tilt moves on that step: one step earlier)
    assert time_to_90pct >= 0.9 * target / params.tilt_rate_limit_radps - DT_S
    # the other axes stay still
    assert np.abs([c.attitude_rad[0] for c in commands]).max() < 1e-12
    assert np.abs([c.position_m[1] for c in commands]).max() < 1e-12


def test_bad_parameters_and_inputs_are_named() -> None:
    with pytest.raises(ValueError, match="tilt_rate_limit_radps"):
        ClassicalParameters(tilt_rate_limit_radps=-1.0)
    with pytest.raises(ValueError, match="specific_force_scale"):
        ClassicalParameters(specific_force_scale=np.array([1.0, 2.0]))
    algorithm = ClassicalWashout()
    with pytest.raises(ValueError, match="dt_s"):
        algorithm.step(algorithm.initial_state(), [0, 0, -9.8], [0, 0, 0], 0.0)


def test_head_specific_force_adds_tangential_and_centripetal_terms() -> None:
    """Head 1 m ahead of the CG: a pitch acceleration and a yaw rate add ω̇×r and ω×(ω×r)."""
    r = np.array([1.0, 0.0, 0.0])
    f = head_specific_force([0.0, 0.0, -GRAVITY_MPS2], [0.0, 0.0, 2.0], [0.0, 3.0, 0.0], r)
    # ω̇×r = (0,3,0)×(1,0,0) = (0,0,−3); ω×(ω×r) = −|ω|² r = (−4,0,0)
    assert f == pytest.approx([-4.0, 0.0, -GRAVITY_MPS2 - 3.0])
