"""Flaps as a run's configuration (simulator/flaps.py): the increments between the table's points, a
scenario and the command line that set them, what the log and the tools say they flew at. Their
aerodynamics against JSBSim's c172p: tests/simulator/test_c172.py."""

from __future__ import annotations

import json
import math
import subprocess
from pathlib import Path

import pytest

from recordings.dataset import load
from simulator.aircraft import load_aircraft
from simulator.flaps import configured, describe, flap_deg
from simulator.scenario import load_scenario
from simulator.trim import trim_straight_level
from tests.helpers import FLIGHTLOOP, free_port

C172 = load_aircraft("c172")


def test_increments_are_linear_between_the_tables_points() -> None:
    """Half-way between 10° and 20°: half-way between their lift, drag and moment (the moment's part
    that does not depend on CL0, CLα and K: all three 0 here, chord 1 m and the reference point's
    arms at the CG's: Cmdf itself)."""
    flaps = C172.flaps
    at_15 = flaps.increments(math.radians(15.0), 0.0, 0.0, 0.0, 1.0)
    assert at_15[0] == pytest.approx(0.25) and at_15[1] == pytest.approx(0.0095)
    assert at_15[2] == pytest.approx(
        (-0.0654 - 0.0981) / 2
        - flaps.reference_point_body_m[1] * 0.0095
        + flaps.reference_point_body_m[0] * 0.25
    )
    assert flaps.increments(flaps.max_rad, 0.0, 0.0, 0.0, 1.0)[0] == pytest.approx(0.35)
    with pytest.raises(ValueError, match="outside 0-30 deg"):
        flaps.increments(math.radians(31.0), 0.0, 0.0, 0.0, 1.0)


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
