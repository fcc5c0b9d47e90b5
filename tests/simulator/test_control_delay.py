"""The added time delay of the pilot's controls (simulator/control_delay.py): the delay line itself, and a
real run (SimNode on a real Zenoh session, fast) whose controls are the undelayed run's, shifted by the
delay's ticks exactly; RunInfo says the delay flown; a scenario carries one."""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest
import zenoh

from recordings import load
from simulator.cli import build_parser
from simulator.control_delay import ControlDelay, control_delay_ticks
from simulator.fly import _config_from_args
from simulator.messages import PilotInput, RunInfo, State
from simulator.scenario import load_scenario
from simulator.sim_node import SimConfig
from tests.helpers import FLIGHTLOOP, fly_and_collect, free_port


def test_the_line_gives_each_input_back_n_ticks_later_and_forgets_on_reset() -> None:
    line = ControlDelay(3)
    inputs = [PilotInput(t_ns=k, seq=k, stick_pitch=0.1 * k) for k in range(6)]
    out = [line.delayed(p) for p in inputs]
    assert out[:3] == [None, None, None] and out[3:] == inputs[:3]
    line.reset()
    assert [line.delayed(p) for p in inputs[:3]] == [None, None, None]
    assert ControlDelay(0).delayed(inputs[0]) is inputs[0]


def test_the_delay_is_whole_ticks_and_bad_delays_are_refused() -> None:
    assert control_delay_ticks(0.1, 2_000_000) == 50
    assert control_delay_ticks(0.0, 2_000_000) == 0
    assert control_delay_ticks(0.013, 10_000_000) == 1
    for bad in (-0.01, 1.5, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="control delay must be 0-1 s"):
            control_delay_ticks(bad, 2_000_000)


def _elevator(session: zenoh.Session, tmp_path: Path, delay_s: float) -> tuple[list[float], list[RunInfo]]:
    script = tmp_path / "doublet.toml"
    script.write_text('[[input]]\naxis = "stick_pitch"\nshape = "doublet"\namplitude = 0.2\nat_s = 1.0\n')
    config = SimConfig(
        aircraft="navion", rate_hz=100.0, mode="fast", duration_s=5.0, run=f"delay{round(delay_s * 1000)}",
        pilot=str(script), control_delay_s=delay_s,
    )  # fmt: skip
    _, got = fly_and_collect(session, config, {"state": State, "run": RunInfo})
    return [s.controls.elevator_rad for s in got["state"]], got["run"]


def test_a_run_with_a_delay_flies_the_same_controls_that_many_ticks_later(
    session: zenoh.Session, tmp_path: Path
) -> None:
    """A doublet at 1 s on the Navion at 100 Hz, with no delay and with 0.15 s: the delayed run's
    elevator is the other's 15 ticks later, to the bit, and the trim before it."""
    plain, _ = _elevator(session, tmp_path, 0.0)
    delayed, info = _elevator(session, tmp_path, 0.15)
    assert len(plain) == len(delayed) == 500
    assert delayed[15:] == plain[:-15]
    assert set(delayed[:15]) == {plain[0]}  # the trim elevator
    assert plain[100] != plain[0]  # the doublet has started by 1 s
    assert info[0].control_delay_s == pytest.approx(0.15)


def test_a_scenario_sets_the_delay_and_the_command_line_overrides_it(tmp_path: Path) -> None:
    """The same scenario flown at several delays is the usual experiment: ``--control-delay`` overrides
    the scenario's, as ``--seed`` does."""
    path = tmp_path / "delayed.toml"
    path.write_text(
        'aircraft = "navion"\ncontrol_delay_s = 0.12\n[initial]\nposition_ned_m = [0.0, 0.0, -1000.0]\n'
    )
    assert load_scenario(str(path)).config.control_delay_s == 0.12
    for extra, expected in (([], 0.12), (["--control-delay", "0.2"], 0.2)):
        args = build_parser("fly").parse_args(["fly", "--scenario", str(path), *extra])
        assert _config_from_args(args).control_delay_s == expected


def test_the_run_command_flies_a_scenario_degraded_both_ways(tmp_path: Path) -> None:
    """``flightloop run SCENARIO --control-delay --sp-damping-scale``: the log's RunInfo says what flew."""
    log = tmp_path / "degraded.mcap"
    done = subprocess.run(
        [*FLIGHTLOOP, "run", "navion-cruise", "--fast", "--duration", "1", "--record", str(log),
         "--control-delay", "0.1", "--sp-damping-scale", "0.5", "--bus", f"tcp/127.0.0.1:{free_port()}"],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    run = load(log).run_at(0.0, 1.0)
    assert run["control_delay_s"] == pytest.approx(0.1) and run["sp_damping_scale"] == 0.5
