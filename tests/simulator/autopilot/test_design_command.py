"""``flightloop design``: the gains and every loop's margins, as a table and as JSON with units."""

from __future__ import annotations

import json

from simulator import cli
from simulator.autopilot.design import GAIN_UNITS, LOOPS


def test_design_json_has_every_gain_and_loop_with_units(capsys) -> None:
    assert cli.main(["design", "navion", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["aircraft"] == "navion" and out["stable"] and out["ok"]
    assert [p["tas"]["value"] for p in out["points"]] == sorted(p["tas"]["value"] for p in out["points"])
    assert set(out["points"][0]["gains"]) == set(GAIN_UNITS)
    assert out["points"][0]["gains"]["k_h"]["unit"] == "(m/s)/m"
    loops = {loop["name"]: loop for loop in out["loops"]}
    assert set(loops) == set(LOOPS)
    assert (
        loops["altitude"]["phase_margin"]["unit"] == "deg"
        and loops["altitude"]["phase_margin"]["value"] >= 45
    )
    assert loops["pitch_damper"]["phase_margin"]["value"] == "inf"  # |L| < 1 everywhere: no crossover


def test_design_table_and_a_refused_condition(capsys) -> None:
    assert cli.main(["design", "navion"]) == 0
    table = capsys.readouterr().out
    assert "closed loops stable" in table and "heading         phi_cmd" in table
    assert cli.main(["design", "navion", "--gamma", "0.05"]) == 2
    assert "design trims straight and level flight" in capsys.readouterr().err
