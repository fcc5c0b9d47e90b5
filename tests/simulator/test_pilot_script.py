"""Pilot scripts: the loader's errors, the shipped scripts, ``fly --pilot`` bit for bit, human override."""

from __future__ import annotations

import subprocess
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import zenoh

from recordings.reader import read_messages
from simulator import bus, messages
from simulator.aircraft import load_aircraft
from simulator.messages import PilotInput, State
from simulator.pilot_script import PilotScriptError, load_pilot_script, shipped_scripts
from simulator.sim_node import HUMAN_OVERRIDE_DEFLECTION, SimConfig, SimNode
from tests.helpers import FLIGHTLOOP, REPO


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    return path


def test_every_shipped_script_loads() -> None:
    names = shipped_scripts()
    assert {"3-2-1-1", "pitch-doublet", "bank-to-bank", "level-turn", "climb-level-off", "pitch-hold"} <= set(
        names
    )
    for name in names:
        plan = load_pilot_script(name)
        assert plan.script.inputs or plan.actions or plan.task is not None


GOOD_INPUT = 'axis = "stick_pitch"\nshape = "doublet"\namplitude = 0.1\n'


@pytest.mark.parametrize(
    ("text", "complaint"),
    [
        ('[[input]]\naxis = "stick_pitch"\nshape = = 3\n', "not valid TOML: Invalid value (at line 3"),
        (f"[[input]]\n{GOOD_INPUT}\n[[input]]\n" + GOOD_INPUT.replace("stick_pitch", "canopy"),
         "line 7: [input[1]] axis: 'canopy' is not one of stick_pitch"),
        (f"[[input]]\n{GOOD_INPUT}width_s = -1\n", "line 5: [input[0]] width_s: must be > 0, not -1"),
        (f"[[input]]\n{GOOD_INPUT}amplitud = 3\n", "line 5: [input[0]] amplitud: unknown key 'amplitud'"),
        (f"[[input]]\n{GOOD_INPUT}at_s = 1\nafter = \"x\"\n", "line 6: [input[0]] after: give one trigger"),
        (f"[[input]]\n{GOOD_INPUT}after = \"nobody\"\n", "line 5: [input[0]] after: 'nobody' names no input"),
        (f"[[input]]\n{GOOD_INPUT}at_s = \"soon\"\n", "line 5: [input[0]] at_s: must be a finite number"),
        ('[[input]]\naxis = "pedal"\nshape = "ramp"\namplitude = 0.1\n',
         "line 1: [input[0]]: shape 'ramp' needs"),
        ('[[input]]\naxis = "pedal"\namplitude = 0.1\n', "line 1: [input[0]]: missing key 'shape'"),
        ('[pilot]\nmodel = "crossover"\ntask = "pitch-hold"\ntarget_m = 3\n',
         "line 4: [pilot] target_m: task"),
        ('[pilot]\nmodel = "guru"\ntask = "pitch-hold"\n', "line 2: [pilot] model: 'guru' is not one of"),
        ('[pilot]\nmodel = "crossover"\ntask = "heading-hold"\ntarget_m = 3\n',
         "line 4: [pilot] target_m: task 'heading-hold' takes target_deg"),
        ('[pilot]\nmodel = "crossover"\ntask = "heading-hold"\nwings_level = true\n',
         "line 4: [pilot] wings_level: the heading-hold task already flies the roll axis"),
        ('[pilot]\nmodel = "crossover"\ntask = "glide-slope"\ntarget_deg = 3\n',
         "line 4: [pilot] target_deg: task 'glide-slope' takes no target: it flies the runway's ILS"),
        ('[pilot]\nmodel = "crossover"\ntask = "glide-slope"\nwings_level = true\n',
         "line 4: [pilot] wings_level: the glide-slope task already flies the roll axis"),
        ('[pilot]\nmodel = "crossover"\ntask = "pitch-hold"\nhold_altitude = true\n',
         "line 4: [pilot] hold_altitude: the pitch-hold task already flies the pitch axis"),
        ('[pilot]\nmodel = "crossover"\ntask = "heading-hold"\nhold_altitude = true\n',
         "line 4: [pilot] hold_altitude: the heading-hold task holds the altitude already"),
        ('[pilot]\nmodel = "crossover"\ntask = "bank-hold"\nhold_altitude = 1\n',
         "line 4: [pilot] hold_altitude: must be true or false, not 1"),
        ('[pilot]\nmodel = "crossover"\ntask = "bank-hold"\nadapt_to_speed = "no"\n',
         "line 4: [pilot] adapt_to_speed: must be true or false, not 'no'"),
        ('[pilot]\nmodel = "crossover"\ntask = "pitch-hold"\ngain = 0\n',
         "line 4: [pilot] gain: 0 is outside 0.05..20"),
        ('[pilot]\nmodel = "crossover"\ntask = "pitch-hold"\nflare_height_m = 5\n',
         "line 4: [pilot] flare_height_m: only the glide-slope task flares, not 'pitch-hold'"),
        ('[pilot]\nmodel = "crossover"\ntask = "glide-slope"\nflare_height_m = 50\n',
         "line 4: [pilot] flare_height_m: 50 is outside 0.5..30"),
        (f"[[input]]\n{GOOD_INPUT}height_below_m = \"low\"\n",
         "line 5: [input[0]] height_below_m: must be a finite number"),
        ('name = "empty"\n', "nothing to fly"),
    ],
)  # fmt: skip
def test_bad_script_errors_name_file_line_key_and_value(tmp_path: Path, text: str, complaint: str) -> None:
    path = write(tmp_path, text)
    with pytest.raises(PilotScriptError) as error:
        load_pilot_script(str(path))
    assert str(error.value).startswith(f"pilot script {path}")
    assert complaint in str(error.value)


def test_unknown_script_name_lists_the_shipped_ones() -> None:
    with pytest.raises(PilotScriptError, match=r"no shipped script of that name .*3-2-1-1"):
        load_pilot_script("barrel-roll")


def fly(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [*FLIGHTLOOP, "fly", "--headless", "--fast", *args],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=120,
    )


def test_bad_script_on_the_command_line_is_one_line_error(tmp_path: Path, endpoint: str) -> None:
    path = write(tmp_path, f"[[input]]\n{GOOD_INPUT}width_s = 0\n")
    result = fly("--duration", "1", "--pilot", str(path), "--bus", endpoint)
    assert result.returncode == 2
    assert result.stderr.strip().splitlines() == [
        f"flightloop: error: pilot script {path}, line 5: [input[0]] width_s: must be > 0, not 0"
    ]


def states(path: Path) -> list[bytes]:
    return [payload for topic, _, _, payload in read_messages(path) if topic.endswith("/state")]


def test_scripted_3211_flies_the_same_log_bit_for_bit(tmp_path: Path, endpoint: str) -> None:
    logs = []
    for name in ("a.mcap", "b.mcap"):
        result = fly(
            "--duration", "20", "--pilot", "3-2-1-1", "--record", str(tmp_path / name), "--bus", endpoint
        )
        assert result.returncode == 0, result.stderr
        logs.append(states(tmp_path / name))
    assert len(logs[0]) == 10_000
    assert logs[0] == logs[1]
    # The elevator follows the script: trim, then 3-2-1-1 of 0.1 x elevator limit, unit width 0.4 s from 2 s.
    decoded = [messages.decode(payload, messages.State) for payload in logs[0]]
    elevator = np.array([s.controls.elevator_rad for s in decoded])
    trim, limit = elevator[0], load_aircraft("navion").elevator_max_rad
    stick = np.round((trim - elevator) / (0.1 * limit), 9)
    edges = np.flatnonzero(np.diff(stick)) + 1
    runs = [(float(part[0]), len(part)) for part in np.split(stick, edges)]
    assert runs == [(0.0, 1000), (1.0, 600), (-1.0, 400), (1.0, 200), (-1.0, 200), (0.0, 10_000 - 2400)]
    theta = np.array([s.euler_rad[1] for s in decoded])
    assert np.ptp(theta[1000:2400]) > np.radians(2.0)  # the aircraft answered the input


def test_a_human_on_the_bus_overrides_the_script_beyond_the_threshold(
    tmp_path: Path, session: zenoh.Session
) -> None:
    path = write(tmp_path, '[[input]]\naxis = "stick_pitch"\nshape = "step"\namplitude = 0.2\n')
    run = "override-test"
    states: list[State] = []
    sub = session.declare_subscriber(
        bus.key(run, "state"), lambda s: states.append(messages.decode(s.payload.to_bytes(), State))
    )
    pilot = session.declare_publisher(bus.key(run, "pilot"))
    node = SimNode(SimConfig(run=run, mode="realtime", pilot=str(path)), session)
    stop = threading.Event()
    thread = threading.Thread(target=node.run, args=(stop,), daemon=True)
    thread.start()
    model, trim = node.model, node.trim.controls
    scripted_elevator = trim.elevator_rad - 0.2 * model.elevator_max_rad

    def wait_for(condition) -> bool:
        deadline = time.monotonic() + 10.0
        while time.monotonic() < deadline:
            if states and condition(states[-1].controls):
                return True
            time.sleep(0.01)
        return False

    try:
        assert wait_for(lambda c: c.elevator_rad == scripted_elevator and c.aileron_rad == trim.aileron_rad)
        pilot.put(messages.encode(PilotInput(t_ns=0, seq=0, stick_roll=0.5, source="human")))
        assert wait_for(lambda c: c.aileron_rad == trim.aileron_rad - 0.5 * model.aileron_max_rad)
        assert states[-1].controls.elevator_rad == trim.elevator_rad  # the human's whole input, not a sum
        small = HUMAN_OVERRIDE_DEFLECTION / 2
        pilot.put(messages.encode(PilotInput(t_ns=0, seq=1, stick_roll=small, source="human")))
        assert wait_for(lambda c: c.elevator_rad == scripted_elevator and c.aileron_rad == trim.aileron_rad)
    finally:
        stop.set()
        thread.join(10)
        node.close()
        sub.undeclare()
        pilot.undeclare()
