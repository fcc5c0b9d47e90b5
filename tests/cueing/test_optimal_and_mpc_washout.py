"""Optimal (LQ) and model-predictive washout: stable designs, washout, constraints kept."""

from __future__ import annotations

import numpy as np
import pytest

from cueing.platform import GRAVITY_MPS2
from cueing.washout import MpcParameters, MpcWashout, OptimalParameters, OptimalWashout, make_algorithm


def surge_step(algorithm, surge_mps2: float, duration_s: float, dt_s: float):
    state = algorithm.initial_state()
    return [
        algorithm.step(state, [surge_mps2 if k * dt_s >= 0.5 else 0.0, 0.0, -GRAVITY_MPS2], np.zeros(3), dt_s)
        for k in range(round(duration_s / dt_s))
    ]


def test_lq_designs_are_stable_and_wash_out_a_sustained_surge() -> None:
    algorithm = OptimalWashout()
    for filt in algorithm.filters:
        assert np.max(np.linalg.eigvals(filt.system.A).real) < 0.0, filt.channel.name
    commands = surge_step(algorithm, 2.0, 60.0, 0.01)
    x = np.array([c.position_m[0] for c in commands])
    pitch = np.array([c.attitude_rad[1] for c in commands])
    ax = np.array([c.acceleration_mps2[0] for c in commands])
    assert ax[50:100].max() > 0.1, "onset cue: the platform accelerates forward"
    assert np.abs(x).max() < 0.25 and abs(commands[-1].velocity_mps[0]) < 1e-3, "bounded, at rest at the end"
    # sustained cue by tilt, same sign as the aircraft's specific force, within the tilt it needs
    assert 0.0 < pitch[-1] < np.arcsin(2.0 / GRAVITY_MPS2) * 1.05


def test_mpc_keeps_its_position_speed_and_acceleration_limits() -> None:
    """A surge step far beyond what the platform can give: the MPC plan stays inside its limits.

    The limits are constraints at the ends of the prediction blocks; between them the plant runs at
    the loop step with the first input held, so a 1 % tolerance covers the inter-sample motion.
    """
    params = MpcParameters(horizon_steps=6, block_s=0.3)
    commands = surge_step(MpcWashout(params), 6.0, 6.0, 0.02)
    x = np.array([c.position_m[0] for c in commands])
    v = np.array([c.velocity_mps[0] for c in commands])
    a = np.array([c.acceleration_mps2[0] for c in commands])
    pitch_rate = np.array([c.euler_rate_radps[1] for c in commands])
    assert np.abs(x).max() <= params.position_limit[0] * 1.01
    assert np.abs(v).max() <= params.rate_limit[0] * 1.01
    assert np.abs(a).max() <= params.acceleration_limit_mps2[0] * (1 + 1e-6)
    assert np.abs(pitch_rate).max() <= params.rate_limit[4] * (1 + 1e-6)
    pitch = np.array([c.attitude_rad[1] for c in commands])
    specific_force = a + GRAVITY_MPS2 * np.sin(pitch)
    assert specific_force[25:50].max() > 0.5, "onset cue within 0.5 s"
    assert pitch[-1] > np.radians(2.0), "sustained cue by tilt"


def test_mpc_keeps_its_time_budget_and_falls_back_to_its_plan() -> None:
    """A budget far too small for a real solve (1 µs for the four channels): the surge channel's OSQP
    solve stops at its share every step and the step flies its shifted last plan (a budget overrun, not a
    failure) — the still channels converge at once from their zero warm start; the commands stay finite
    and the platform at rest. With the default 1 ms budget the same surge is cued."""
    starved = MpcWashout(MpcParameters(solve_budget_s=1e-6))
    state = starved.initial_state()
    for _ in range(20):
        command = starved.step(state, [4.0, 0.0, -GRAVITY_MPS2], np.zeros(3), 0.01)
        assert np.all(np.isfinite(command.position_m)) and np.all(np.isfinite(command.attitude_rad))
    assert state.budget_overruns == 20 and state.solver_failures == 0  # the surge channel, every step
    assert np.abs(command.position_m).max() == 0.0  # never solved: the zero plan, flown
    normal = MpcWashout()
    state = normal.initial_state()
    commands = [normal.step(state, [4.0, 0.0, -GRAVITY_MPS2], np.zeros(3), 0.01) for _ in range(20)]
    assert np.abs(commands[-1].position_m).max() > 1e-3  # it cues the surge


def test_bad_parameters_and_names_are_reported() -> None:
    with pytest.raises(ValueError, match="rate_weight"):
        OptimalParameters(rate_weight=0.0)
    with pytest.raises(ValueError, match="solver"):
        MpcParameters(solver="cplex")
    with pytest.raises(ValueError, match="horizon_steps"):
        MpcParameters(horizon_steps=0)
    with pytest.raises(ValueError, match="classical, optimal, mpc"):
        make_algorithm("adaptive")
