"""Flaps (simulator/flaps.py): the increments between the table's points, a scenario and the command
line that set them, what the log and the tools say they flew at; flaps that move in flight (JSBSim's
kinematic, the airframe at any position, a script lowering them under the autopilot). Their
aerodynamics and the response to lowering them against JSBSim's c172p: tests/simulator/test_c172.py."""

from __future__ import annotations

import json
import math
import subprocess
from pathlib import Path

import jsbsim
import msgspec
import pytest

from recordings.dataset import load
from simulator import airframe, messages
from simulator.aircraft import load_aircraft
from simulator.flaps import Flaps, configured, describe, flap_deg
from simulator.flight import Flight
from simulator.messages import State
from simulator.scenario import load_scenario
from simulator.sim_node import SimConfig
from simulator.trim import trim_straight_level
from tests.helpers import FLIGHTLOOP, fly_and_collect, free_port

C172 = load_aircraft("c172")


def test_increments_are_linear_between_the_tables_points() -> None:
    """Half-way between 10° and 20°: half-way between their lift, drag and moment; full flap the
    table's last; beyond it refused."""
    flaps = C172.flaps
    assert flaps.increments(math.radians(15.0)) == pytest.approx((0.25, 0.0095, (-0.0654 - 0.0981) / 2))
    assert flaps.increments(flaps.max_rad) == pytest.approx((0.35, 0.018, -0.114))
    with pytest.raises(ValueError, match="outside 0-30 deg"):
        flaps.increments(math.radians(31.0))


def test_the_lateral_increments_are_linear_and_zero_where_not_given() -> None:
    """The C172's CYβ, CYp, CYr and Clr changes (JSBSim's c172p: linear from 0 to 30°): a third of full
    flap's at 10°; a Flaps without lateral tables changes none of them."""
    flaps = C172.flaps
    full = flaps.lateral_increments(flaps.max_rad)
    assert full == pytest.approx((0.088825, -0.086, -0.052, 0.0448))
    assert flaps.lateral_increments(math.radians(10.0)) == pytest.approx([v / 3 for v in full], abs=1e-6)
    plain = Flaps(flaps.deflection_rad, flaps.lift_nd, flaps.drag_nd, flaps.pitch_moment_nd, flaps.transit_s)
    assert plain.lateral_increments(flaps.max_rad) == (0.0, 0.0, 0.0, 0.0)
    assert plain.increments(flaps.max_rad) == flaps.increments(flaps.max_rad)


def test_a_configured_model_says_so() -> None:
    full = configured(C172, 30.0)
    assert flap_deg(full) == 30.0 and flap_deg(C172) == 0.0 and full.key == "c172"
    assert describe(full) == "Cessna 172P, flaps 30°" and describe(C172) == "Cessna 172P"


def test_a_scenario_flies_at_its_flaps(tmp_path: Path) -> None:
    """``flap_deg`` in a scenario: the run's config carries it and the start is trimmed with them (α
    3.8° lower at 35 m/s: the lift they add)."""
    text = (
        'aircraft = "c172"\n{flaps}[initial]\nposition_ned_m = [0.0, 0.0, -300.0]\n'
        "[initial.trim]\ntas_mps = 35.0\n"
    )
    alphas = {}
    for flaps in (0.0, 30.0):
        path = tmp_path / f"flaps-{flaps:g}.toml"
        path.write_text(text.format(flaps=f"flap_deg = {flaps}\n"))
        config = load_scenario(str(path)).config
        assert config.flap_deg == flaps
        alphas[flaps] = config.start.alpha_rad
    expected = trim_straight_level(configured(C172, 30.0), 300.0, 35.0).alpha_rad
    assert alphas[30.0] == pytest.approx(expected, abs=1e-6)
    assert math.degrees(alphas[0.0] - alphas[30.0]) == pytest.approx(3.8, abs=0.15)


def test_fly_with_flaps_logs_them_and_the_tools_take_them(tmp_path: Path) -> None:
    """``fly --flaps 30``: the log's RunInfo and run-started Event say so, the State's α is the flapped
    trim's; ``trim --flaps`` prints the same trim, with the flaps in its header and JSON; an aircraft
    without flaps, a deflection beyond them or flaps beside a scenario: one line, exit 2."""
    log = tmp_path / "flaps.mcap"
    done = subprocess.run(
        [*FLIGHTLOOP, "fly", "--headless", "--fast", "--aircraft", "c172", "--flaps", "30", "--speed", "35",
         "--duration", "1", "--record", str(log), "--bus", f"tcp/127.0.0.1:{free_port()}"],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    recording = load(log)
    assert recording.run_at(0.0, 1.0)["flap_deg"] == 30.0
    assert any("Cessna 172P, flaps 30° at 500 Hz" in text for text in recording["events"]["text"])
    trimmed = trim_straight_level(configured(C172, 30.0), C172.trim_altitude_m, 35.0)
    assert recording["state"]["alpha_rad"][0] == pytest.approx(trimmed.alpha_rad, abs=1e-6)

    out = subprocess.run([*FLIGHTLOOP, "trim", "c172", "--flaps", "30", "--speed", "35", "--json"],
                         capture_output=True, text=True)  # fmt: skip
    figures = json.loads(out.stdout)
    assert figures["flaps"] == {"value": 30.0, "unit": "deg"}
    assert figures["trim"]["alpha"]["value"] == pytest.approx(trimmed.alpha_rad, abs=1e-9)
    text = subprocess.run([*FLIGHTLOOP, "hq", "c172", "--flaps", "20", "--speed", "35"],
                          capture_output=True, text=True)  # fmt: skip
    assert text.returncode == 0 and text.stdout.startswith("Cessna 172P, flaps 20° (c172)"), text.stderr
    bus = ["--bus", f"tcp/127.0.0.1:{free_port()}"]
    for args, message in (
        (["fly", "--headless", "--aircraft", "navion", "--flaps", "10", *bus], "Ryan Navion has no flaps"),
        (["fly", "--headless", "--aircraft", "c172", "--flaps", "45", *bus], "45 deg is outside 0-30 deg"),
        (
            ["fly", "--headless", "--scenario", "navion-cruise", "--flaps", "10", *bus],
            "--flaps: set by the scenario",
        ),
        (["trim", "c172", "--flaps", "-5"], "-5 deg is outside 0-30 deg"),
    ):
        bad = subprocess.run([*FLIGHTLOOP, *args], capture_output=True, text=True, timeout=60)
        assert bad.returncode == 2 and message in bad.stderr and bad.stderr.count("\n") == 1, bad.stderr


# ---- flaps that move in flight -------------------------------------------------------------------


def test_the_flaps_move_as_jsbsims_c172p_kinematic_moves_them() -> None:
    """Lever to 30° from up, then back to 10° while they run: our ``Flaps.moved`` against JSBSim's
    ``fcs/flap-pos-deg`` at its 120 Hz, step for step (to 1e-9 deg: the same traverse, 0-10° in 2 s,
    then 1 s per 10°); full travel in 4 s."""
    fdm = jsbsim.FGFDMExec(None)
    fdm.set_debug_level(0)
    assert fdm.load_model("c172p")
    fdm["ic/h-sl-ft"], fdm["ic/vt-fps"] = 3000.0, 120.0
    fdm.run_ic()
    dt, flaps, ours = fdm.get_delta_t(), C172.flaps, 0.0
    for k in range(round(8.0 / dt)):
        lever = 30.0 if k * dt < 4.5 else 10.0
        fdm["fcs/flap-cmd-norm"] = lever / 30.0
        fdm.run()
        ours = flaps.moved(ours, math.radians(lever), dt)
        assert math.degrees(ours) == pytest.approx(fdm["fcs/flap-pos-deg"], abs=1e-9)
        if k == round(4.0 / dt):
            assert math.degrees(ours) == pytest.approx(30.0)
    assert math.degrees(ours) == pytest.approx(10.0)
    assert flaps.moved(0.0, math.radians(50.0), 10.0) == flaps.max_rad  # the lever stops at full flap
    assert flaps.moved(flaps.max_rad, -1.0, 10.0) == 0.0


@pytest.mark.parametrize("deg", [0.0, 5.0, 10.0, 17.5, 30.0])
def test_the_airframe_at_a_flap_position_is_the_model_configured_there(deg: float) -> None:
    """``Controls.flap_rad`` on the file's model gives the rates, forces and outputs of the model
    configured at that deflection, exactly (the same increments, computed per evaluation instead of
    once), RK4 and AB2 steps included; None is the model's own; a NaN position makes the rates NaN (the
    sim freezes the airframe) and beyond full flap is full flap."""
    trim = trim_straight_level(C172, 300.0, 40.0)
    x, controls = list(trim.state), trim.controls
    x[4], x[10], x[12] = 2.0, 0.1, -0.05  # sideslip, roll and yaw rate: the lateral increments act too
    x = tuple(x)
    moved = msgspec.structs.replace(controls, flap_rad=math.radians(deg))
    model = configured(C172, deg)
    assert airframe.derivatives(C172, x, moved) == airframe.derivatives(model, x, controls)
    assert airframe.outputs(C172, x, moved) == airframe.outputs(model, x, controls)
    assert airframe.step(C172, x, moved, 0.002) == airframe.step(model, x, controls, 0.002)
    first, history = airframe.step_ab2(C172, x, moved, 0.002)
    assert first == airframe.step_ab2(model, x, controls, 0.002)[0]
    assert (
        airframe.step_ab2(C172, first, moved, 0.002, history=history)[0]
        == (airframe.step_ab2(model, first, controls, 0.002, history=history)[0])
    )
    assert airframe.derivatives(model, x, msgspec.structs.replace(controls, flap_rad=None)) == (
        airframe.derivatives(model, x, controls)
    )
    nan = airframe.derivatives(C172, x, msgspec.structs.replace(controls, flap_rad=math.nan))
    assert not airframe.is_finite(nan)
    beyond = msgspec.structs.replace(controls, flap_rad=math.radians(40.0))
    assert airframe.derivatives(C172, x, beyond) == airframe.derivatives(configured(C172, 30.0), x, controls)


FLAPS_SCRIPT = """name = "flaps in stages"
[[autopilot]]
engage = ["altitude_hold", "cas_hold", "heading_hold"]
at_s = 0.5
[[input]]
axis = "flaps"
shape = "step"
amplitude = 10.0
at_s = 2.0
[[input]]
axis = "flaps"
shape = "step"
amplitude = 20.0
at_s = 8.0
[[input]]
axis = "brake"
shape = "step"
amplitude = 0.3
at_s = 1.0
"""


def test_a_script_lowers_the_flaps_in_stages_under_the_autopilot(session, tmp_path: Path) -> None:
    """A script's ``flaps`` steps (10° at 2 s, 20° more at 8 s) with the autopilot holding altitude,
    CAS and heading (a real SimNode on a loopback Zenoh session, fast, 200 Hz): every State's
    ``controls.flap_rad`` is where ``Flaps.moved`` has the flaps by then (exactly: the sim moves them
    so), through the autopilot's law, which flies the surfaces and throttle and leaves the flaps and the
    pilot's brakes as they are; the autopilot keeps the altitude within 3 m and the CAS within 1 m/s
    while the flaps add 0.35 of lift, and the trim's α falls by 3.5°."""
    script = tmp_path / "flaps.toml"
    script.write_text(FLAPS_SCRIPT)
    rate_hz = 200.0
    config = SimConfig(
        aircraft="c172", mode="fast", rate_hz=rate_hz, duration_s=30.0, tas_mps=40.0, altitude_m=1000.0,
        pilot=str(script), run="flaps-stages",
    )  # fmt: skip
    summary, got = fly_and_collect(session, config, {"state": State})
    states = got["state"]
    assert len(states) == summary.ticks == 6000
    flaps, position, dt = C172.flaps, 0.0, 1.0 / rate_hz
    for k, state in enumerate(states):
        assert state.controls.flap_rad == position, k
        lever = 30.0 if k * dt >= 8.0 else (10.0 if k * dt >= 2.0 else 0.0)
        position = flaps.moved(position, math.radians(lever), dt)
    assert states[-1].controls.flap_rad == flaps.max_rad
    assert all(s.controls.brake == 0.3 for s in states if s.t_ns >= 1.1e9)
    flown = [s for s in states if s.t_ns >= 1e9]
    assert max(abs(s.h_msl_m - 1000.0) for s in flown) < 3.0
    cas0 = states[0].cas_mps
    assert max(abs(s.cas_mps - cas0) for s in flown) < 1.0
    assert math.degrees(states[0].alpha_rad - states[-1].alpha_rad) == pytest.approx(3.5, abs=0.5)


def test_a_flap_lever_out_of_range_is_refused_by_name() -> None:
    """On the bus a PilotInput's ``flaps_deg`` is 0–90 (the aircraft's range then limits it) or null."""
    good = messages.decode(b'{"t_ns": 0, "seq": 0, "flaps_deg": 20.0}', messages.PilotInput)
    assert good.flaps_deg == 20.0
    assert messages.decode(b'{"t_ns": 0, "seq": 0}', messages.PilotInput).flaps_deg is None
    for bad in (b"120.0", b"-5.0", b'"full"'):
        with pytest.raises(msgspec.ValidationError, match="flaps_deg"):
            messages.decode(b'{"t_ns": 0, "seq": 0, "flaps_deg": ' + bad + b"}", messages.PilotInput)


def test_a_script_that_moves_flaps_an_aircraft_does_not_have_is_refused(tmp_path: Path) -> None:
    """``fly --pilot`` with a flaps input on the Navion: one line naming the script and the aircraft,
    exit 2 (the run does not start and fly the script without them)."""
    script = tmp_path / "flaps.toml"
    script.write_text(FLAPS_SCRIPT)
    bad = subprocess.run(
        [*FLIGHTLOOP, "fly", "--headless", "--fast", "--aircraft", "navion", "--pilot", str(script),
         "--duration", "1", "--bus", f"tcp/127.0.0.1:{free_port()}"],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1, bad.stderr
    assert "pilot script 'flaps in stages' moves the flaps; Ryan Navion has none" in bad.stderr


def test_a_reset_puts_the_flaps_back_and_an_aircraft_without_them_has_none_to_move() -> None:
    """``Flight``: the lever at 30° moves the C172's flaps from 10° (its run's), a reset puts flaps and
    lever back at 10°; the F-16 (DAVE-ML, no flaps) has no position, whatever the lever, and resets."""
    flight = Flight(SimConfig(aircraft="c172", flap_deg=10.0))
    start = flight.flap_position(30.0)
    assert start == pytest.approx(math.radians(10.0)) and flight.flap_position(None) > start
    flight.reset_flaps()
    assert flight.flap_position(None) == flight.flap_position(None) == start
    f16 = Flight(SimConfig(aircraft="f16"))
    assert f16.flap_position(20.0) is None
    f16.reset_flaps()
    assert f16.flap_position(None) is None
