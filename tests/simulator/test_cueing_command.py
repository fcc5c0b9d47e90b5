"""``flightloop cueing compare`` as a real process: the standard set, a recorded flight, the errors."""

from __future__ import annotations

import csv
import json
import subprocess
import xml.dom.minidom
from pathlib import Path

import numpy as np
import pytest

from tests.helpers import FLIGHTLOOP

MANOEUVRES = ["take_off_roll", "pitch_doublet", "coordinated_turn", "turbulence"]


def flightloop(*args: str, timeout_s: float = 240.0) -> subprocess.CompletedProcess:
    return subprocess.run([*FLIGHTLOOP, *args], capture_output=True, text=True, timeout=timeout_s)


def test_compare_on_the_standard_set_scores_each_algorithm_and_writes_a_report(tmp_path: Path) -> None:
    report = tmp_path / "report"
    args = ["cueing", "compare", "--algorithms", "classical,neutral", "--platform", "moog", "--rate", "30"]
    result = flightloop(*args, "--json", "--report", str(report))
    assert result.returncode == 0, result.stderr
    out = json.loads(result.stdout)
    assert out["platform"] == "moog_6dof2000e" and out["rate_hz"] == 30.0
    runs = {(r["manoeuvre"], r["algorithm"]): r for r in out["runs"]}
    assert set(runs) == {(m, a) for m in MANOEUVRES for a in ("classical", "neutral")}
    assert all(r["envelope_violations"] == 0 for r in runs.values())
    # cueing beats no motion on the sustained surge of the take-off roll, raw and perceived
    for field in ("rms_specific_force_error_mps2", "perceived_rms_specific_force_error_mps2"):
        assert runs["take_off_roll", "classical"][field][0] < runs["take_off_roll", "neutral"][field][0]
    assert runs["take_off_roll", "neutral"]["workspace_use"] < 1e-12
    assert 0.0 < runs["take_off_roll", "classical"]["workspace_use"] <= 1.0
    # the report: the table, the scores, a CSV per run and an SVG per manoeuvre
    assert "envelope_violations" in (report / "scores.json").read_text()
    assert "take_off_roll" in (report / "table.txt").read_text()
    with open(report / "pitch_doublet_classical.csv") as stream:
        rows = list(csv.DictReader(stream))
    assert len(rows) == 12 * 30  # 12 s at 30 Hz
    assert float(rows[-1]["t_s"]) == pytest.approx(359 / 30, rel=1e-8)  # %.9g in the CSV
    assert {"aircraft_f_z_mps2", "platform_f_z_mps2", "perceived_platform_omega_y_radps", "leg_6_m"} <= set(
        rows[0]
    )
    svg = xml.dom.minidom.parse(str(report / "coordinated_turn.svg"))
    assert len(svg.getElementsByTagName("polyline")) == 4 * 3  # 4 panels: aircraft + 2 platforms


def test_compare_on_a_recorded_flight(tmp_path: Path, endpoint: str) -> None:
    log = tmp_path / "flight.mcap"
    fly = ["fly", "--headless", "--fast", "--duration", "10", "--pilot", "3-2-1-1", "--record", str(log)]
    result = flightloop(*fly, "--bus", endpoint)
    assert result.returncode == 0, result.stderr
    result = flightloop("cueing", "compare", "--log", str(log), "--algorithms", "classical,mpc")
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    assert lines[0] == "platform moog_6dof2000e, cueing at 60 Hz"
    rows = [line.split() for line in lines[3:]]
    assert [row[:2] for row in rows] == [["flight", "classical"], ["flight", "mpc"]]
    assert all(row[-2] == "0" for row in rows)  # envelope_violations
    assert all(np.isfinite(float(value)) for row in rows for value in row[2:6])


def test_compare_on_a_scenario_flies_it_and_scores_its_motion() -> None:
    """``--scenario``: the shipped C172 approach (shear, a 1 − cos gust, moderate turbulence) flown
    headless for 8 s, then classical washout scored on its motion, inside the envelope."""
    result = flightloop(
        "cueing", "compare", "--scenario", "c172-turbulent-approach", "--duration", "8",
        "--algorithms", "classical", "--json",
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    scores = json.loads(result.stdout)
    text = json.dumps(scores)
    assert "c172-turbulent-approach" in text and "classical" in text
    assert '"envelope_violations": 0' in text


def test_bad_input_is_one_line_and_exit_code_2(tmp_path: Path) -> None:
    cases = [
        (["--scenario", "x.toml"], "x.toml"),
        (["--algorithms", "classical,wobbly"], "unknown cueing algorithm 'wobbly'"),
        (["--platform", "stewie"], "unknown platform 'stewie'"),
        (["--log", str(tmp_path / "missing.mcap")], "missing.mcap"),
    ]
    for args, text in cases:
        result = flightloop("cueing", "compare", *args, timeout_s=60)
        assert result.returncode == 2, (args, result.stderr)
        assert result.stderr.count("\n") == 1 and text in result.stderr, result.stderr


def test_tune_runs_end_to_end_and_reports_before_and_after(tmp_path: Path) -> None:
    args = ["cueing", "tune", "--algorithm", "classical", "--manoeuvres", "pitch_doublet", "--budget", "4"]
    result = flightloop(*args, "--rate", "30", "--json")
    assert result.returncode == 0, result.stderr
    out = json.loads(result.stdout)
    assert out["platform"] == "moog_6dof2000e" and out["manoeuvres"] == ["pitch_doublet"]
    assert 1 <= out["evaluations"] <= 4
    assert out["tuned_cost"] <= out["default_cost"]
    assert set(out["default"]) == set(out["tuned"]) and "tilt_rate_limit_radps" in out["tuned"]
    assert [(r["manoeuvre"], r["algorithm"]) for r in out["runs"]] == [
        ("pitch_doublet", "default"),
        ("pitch_doublet", "tuned"),
    ]
    assert all(r["envelope_violations"] == 0 for r in out["runs"])
    assert out["runs"][1]["cost"] == pytest.approx(out["tuned_cost"], rel=1e-9)
    text = flightloop(*args, "--rate", "30")
    assert text.returncode == 0, text.stderr
    assert "perceived-error cost" in text.stdout and "pitch_doublet     tuned" in text.stdout
    # what a scenario takes: the tuned fields (not the knobs), printed as a table to paste and in the JSON
    from cueing.tuning import KNOBS
    from simulator.scenario import load_scenario

    fields = out["tuned_parameters"]
    assert (
        set(fields) == {knob.field for knob in KNOBS["classical"]} and len(fields["angular_rate_scale"]) == 3
    )
    assert fields["tilt_rate_limit_radps"] == out["tuned"]["tilt_rate_limit_radps"]
    assert fields["angular_rate_scale"][0] == out["tuned"]["w_scale_roll"]
    pasted = text.stdout[text.stdout.index("[cueing.parameters]") :].split("\ncost per manoeuvre")[0]
    scenario = tmp_path / "tuned.toml"
    scenario.write_text(f'aircraft = "navion"\n[cueing]\nalgorithm = "classical"\n{pasted}\n')
    assert load_scenario(str(scenario)).config.cueing_parameters == fields  # the same search, run twice


@pytest.mark.parametrize(
    ("bad", "message"),
    [
        (["--algorithm", "mpc"], "tunable algorithms are classical, optimal"),
        (["--manoeuvres", "loop"], "choose from take_off_roll"),
        (["--budget", "0"], "--budget 0"),
        (["--rate", "20"], "fails size condition"),
    ],
)
def test_bad_tune_options_are_one_line_and_exit_code_2(bad: list[str], message: str, capsys) -> None:
    from simulator.cli import main

    assert main(["cueing", "tune", *bad]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err, err
