"""``flightloop design``: the gains and every loop's margins, as a table and as JSON with units."""

from __future__ import annotations

import json

import pytest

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


def test_design_of_the_lqr_and_ndi_laws(capsys) -> None:
    """``--law lqr``: the LQR report for every schedule point, its closed loops all stable and every
    implemented loop-at-input phase margin at least 45 deg; ``--law ndi``: bandwidths and the control
    effectiveness (elevator pitches the aircraft nose down: q̇/δe < 0). A loop step out of range is a
    one-line error."""
    assert cli.main(["design", "c172", "--law", "lqr", "--json", "--dt", "0.01"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["law"] == "lqr" and report["dt_s"] == 0.01 and len(report["schedule"]) == 3
    for point in report["schedule"]:
        for d in point["designs"].values():
            assert all(m["eigenvalue"][0] < 0.0 for m in d["closed_loop"])
            assert all(m["phase_deg"] is None or m["phase_deg"] >= 45.0 for m in d["margins_implemented"])
    assert cli.main(["design", "navion", "--law", "ndi"]) == 0
    table = capsys.readouterr().out
    assert "control effectiveness" in table and "rate_radps" in table
    assert cli.main(["design", "navion", "--law", "ndi", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["effectiveness_radps2_per_rad"][1][0] < 0.0
    for law in ("lqr", "flightloop"):  # refused whichever law, though the flightloop law does not use it
        with pytest.raises(SystemExit) as exit_:
            cli.main(["design", "navion", "--law", law, "--dt", "0"])
        assert exit_.value.code == 2
        assert "argument --dt: must be a loop step in (0, 0.1] s, got '0'" in capsys.readouterr().err
