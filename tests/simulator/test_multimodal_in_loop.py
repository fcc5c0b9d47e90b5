"""The multimodal pilot in the sim: bank- and pitch-hold pilot scripts whose pilot feels the sim's own cueing
output (the cueing stage's platform angular rate), on a real bus session in this process.

A platform that never moves (the neutral washout) must give the run without a platform bit for bit: the
vestibular path then gets exactly zero and the pilot is its visual path. The classical washout moves the
cab, but what it gives about the task's axis with the aircraft's whole motion (its tilt coordination of
the head's lateral or longitudinal acceleration, besides its rotational channel) lags the attitude rate
and grows with frequency: the pilot, who learns that before the flight, finds that any weight on it lowers
its crossover and ignores it, so it flies the no-platform run bit for bit, without the ringing the old
roll-only learning gave (8.4°/s RMS roll rate). Pitch: 5° steps on the Navion and the C172.
"""

from __future__ import annotations

import numpy as np
import pytest

from simulator import bus, messages
from simulator.sim_node import SimConfig
from tests.helpers import fly_and_collect, free_port

BANK = '[pilot]\nmodel = "multimodal"\ntask = "bank-hold"\ntarget_deg = 20.0\nat_s = 1.0\nremnant = 0.002\n'
PITCH = '[pilot]\nmodel = "multimodal"\ntask = "pitch-hold"\ntarget_deg = 5.0\nat_s = 1.0\nremnant = 0.002\n'
RUNS = {
    "bank none": ("navion", BANK, "none"),
    "bank neutral": ("navion", BANK, "neutral"),
    "bank classical": ("navion", BANK, "classical"),
    "navion pitch classical": ("navion", PITCH, "classical"),
    "c172 pitch classical": ("c172", PITCH, "classical"),
}


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, dict[str, list]]:
    folder = tmp_path_factory.mktemp("multimodal")
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    out = {}
    session = bus.open_session(endpoint)
    try:
        for name, (aircraft, text, cueing) in RUNS.items():
            script = folder / f"{name.replace(' ', '-')}.toml"
            script.write_text(text)
            config = SimConfig(
                aircraft=aircraft, rate_hz=500, mode="fast", duration_s=8.0, run=name.replace(" ", "-"),
                pilot=str(script), cueing=cueing, seed=3,
            )  # fmt: skip
            types = {"state": messages.State, "cueing": messages.CueingState}
            out[name] = fly_and_collect(session, config, types)[1]
    finally:
        session.close()
    return out


def _angle_deg(states: list[messages.State], axis: int) -> np.ndarray:
    return np.degrees([s.euler_rad[axis] for s in states])


def _late(states: list[messages.State], values: np.ndarray) -> np.ndarray:
    t = np.array([s.t_ns for s in states]) * 1e-9
    return values[t > 5.0]


def test_a_platform_that_never_moves_is_no_platform(runs) -> None:
    assert [s.euler_rad for s in runs["bank neutral"]["state"]] == [
        s.euler_rad for s in runs["bank none"]["state"]
    ]
    assert all(c.platform_omega_radps == (0.0, 0.0, 0.0) for c in runs["bank neutral"]["cueing"])


def test_the_pilot_ignores_the_classical_washouts_false_roll_cue_and_does_not_ring(runs) -> None:
    """The cab rolls (more than 1°/s somewhere, mostly tilt coordination), the pilot learnt that using it
    costs crossover: the bank run is the no-platform run bit for bit, bank within 1° of the 20° target and
    roll rate under 2°/s RMS over 5-8 s (the roll-only learning rang at 8.4°/s RMS)."""
    felt = np.array([c.platform_omega_radps[0] for c in runs["bank classical"]["cueing"]])
    assert np.max(np.abs(felt)) > np.radians(1.0)
    states = runs["bank classical"]["state"]
    assert [s.euler_rad for s in states] == [s.euler_rad for s in runs["bank none"]["state"]]
    assert abs(np.mean(_late(states, _angle_deg(states, 0))) - 20.0) < 1.0
    p = _late(states, np.degrees([s.omega_body_radps[0] for s in states]))
    assert np.sqrt(np.mean(p**2)) < 2.0


@pytest.mark.parametrize("name", ["navion pitch classical", "c172 pitch classical"])
def test_the_pitch_hold_pilot_holds_a_5_degree_step_with_the_classical_washout(runs, name: str) -> None:
    """Pitch within 1° of trim + 5° on average over 5-8 s (the pilot's slow retrim leaves ≈ 0.4-0.5°) and
    pitch rate under 2°/s RMS there (measured 0.5°/s on both: the C172's design keeps 2 dB of gain
    margin; with the crossover law's 0.4 dB it rang at 4.5 rad/s); the cab pitched (over 1°/s)."""
    states = runs[name]["state"]
    theta = _angle_deg(states, 1)
    assert abs(np.mean(_late(states, theta)) - theta[0] - 5.0) < 1.0
    q = _late(states, np.degrees([s.omega_body_radps[1] for s in states]))
    assert np.sqrt(np.mean(q**2)) < 2.0
    felt = np.array([c.platform_omega_radps[1] for c in runs[name]["cueing"]])
    assert np.max(np.abs(felt)) > np.radians(1.0)
