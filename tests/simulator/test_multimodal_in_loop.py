"""The multimodal pilot in the sim: a bank-hold pilot script whose pilot feels the sim's own cueing output
(the cueing stage's platform angular rate), on a real bus session in this process.

A platform that never moves (the neutral washout) must give the run without a platform bit for bit: the
vestibular path then gets exactly zero and the pilot is its visual path. With the classical washout the
platform rolls (its rotational channel, and its tilt coordination of the lateral specific force of the
bank) and the pilot's stick is not the same; the bank is held on average though the loop rings (the
lateral channel's cab roll is a cue the pilot did not learn: simulator/data/scripts/README.md).
"""

from __future__ import annotations

import numpy as np
import pytest

from simulator import bus, messages
from simulator.sim_node import SimConfig
from tests.helpers import fly_and_collect, free_port

SCRIPT = '[pilot]\nmodel = "multimodal"\ntask = "bank-hold"\ntarget_deg = 20.0\nat_s = 1.0\nremnant = 0.002\n'


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, dict[str, list]]:
    script = tmp_path_factory.mktemp("multimodal") / "bank.toml"
    script.write_text(SCRIPT)
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    out = {}
    session = bus.open_session(endpoint)
    try:
        for cueing in ("none", "neutral", "classical"):
            config = SimConfig(
                aircraft="navion", rate_hz=500, mode="fast", duration_s=8.0, run=f"multimodal-{cueing}",
                pilot=str(script), cueing=cueing, seed=3,
            )  # fmt: skip
            types = {"state": messages.State, "cueing": messages.CueingState}
            out[cueing] = fly_and_collect(session, config, types)[1]
    finally:
        session.close()
    return out


def _bank_deg(states: list[messages.State]) -> np.ndarray:
    return np.degrees([s.euler_rad[0] for s in states])


def test_a_platform_that_never_moves_is_no_platform(runs) -> None:
    assert [s.euler_rad for s in runs["neutral"]["state"]] == [s.euler_rad for s in runs["none"]["state"]]
    assert all(c.platform_omega_radps == (0.0, 0.0, 0.0) for c in runs["neutral"]["cueing"])


def test_the_pilot_feels_the_classical_washout_and_holds_the_bank(runs) -> None:
    """Bank within 2.5° of the 20° target over the last 3 s in both runs; the platform rolled at more than
    1°/s, and the flown bank differs from the still-platform run's by more than 0.1° somewhere."""
    felt = np.array([c.platform_omega_radps[0] for c in runs["classical"]["cueing"]])
    assert np.max(np.abs(felt)) > np.radians(1.0)
    for name in ("none", "classical"):
        states = runs[name]["state"]
        t = np.array([s.t_ns for s in states]) * 1e-9
        assert np.abs(np.mean(_bank_deg(states)[t > 5.0]) - 20.0) < 2.5, name
    moved, still = _bank_deg(runs["classical"]["state"]), _bank_deg(runs["none"]["state"])
    assert len(moved) == len(still) and np.max(np.abs(moved - still)) > 0.1
