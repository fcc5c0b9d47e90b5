"""``flightloop trim`` and ``flightloop modes`` as a user runs them: real subprocesses (JSON parsed), and,
where only the output matters, the same entry point in-process (``simulator.cli.main``), as process
start-up (the CLI imports Zenoh) costs seconds on a loaded machine."""

from __future__ import annotations

import json
import math
import subprocess

import pytest

from simulator.aircraft import load_aircraft
from simulator.cli import main
from simulator.trim import FlightCondition, trim
from tests.helpers import FLIGHTLOOP, REPO


def flightloop(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([*FLIGHTLOOP, *args], cwd=REPO, capture_output=True, text=True, timeout=60)


def test_trim_json_is_the_library_trim_with_units() -> None:
    done = flightloop("trim", "navion", "--alt", "1500", "--speed", "50", "--bank", "0.3", "--json")
    assert done.returncode == 0, done.stderr
    data = json.loads(done.stdout)
    expected = trim(load_aircraft("navion"), FlightCondition(1500.0, 50.0, bank_rad=0.3))
    assert data["aircraft"] == "navion"
    assert data["condition"]["kind"] == "turn"
    assert data["condition"]["altitude"] == {"value": 1500.0, "unit": "m"}
    assert data["condition"]["tas"] == {"value": 50.0, "unit": "m/s"}
    t = data["trim"]
    assert t["alpha"] == {"value": expected.alpha_rad, "unit": "rad"}
    assert t["phi"]["value"] == pytest.approx(0.3)
    assert t["turn_rate"] == {"value": expected.turn_rate_radps, "unit": "rad/s"}
    assert t["throttle"] == {"value": expected.controls.throttle, "unit": "1"}
    assert t["residual_max"]["value"] < 1e-6
    assert all(set(v) == {"value", "unit"} for v in t.values())


def in_process(capsys: pytest.CaptureFixture, *args: str) -> tuple[int, str, str]:
    """Exit code, stdout and stderr of ``flightloop ARGS`` run through the CLI's entry point."""
    try:
        code = main(list(args))
    except SystemExit as exit_:  # argparse errors and --help
        code = exit_.code
    out, err = capsys.readouterr()
    return code, out, err


def test_trim_table_and_other_conditions(capsys: pytest.CaptureFixture) -> None:
    code, out, err = in_process(capsys, "trim", "f16", "--vertical-speed", "5")
    assert code == 0, err
    lines = out.splitlines()
    assert lines[0].startswith("F-16") and "climb" in lines[0]
    assert any(line.split()[0] == "elevator" and "rad" in line and "deg" in line for line in lines[1:])
    code, out, err = in_process(capsys, "trim", "c172", "--ground", "--json")
    assert code == 0, err
    g = json.loads(out)
    assert g["condition"] == {"kind": "ground"} and g["trim"]["height_cg"]["unit"] == "m"
    code, out, err = in_process(capsys, "trim", "navion", "--lat", "0.8", "--lon", "0.1", "--json")
    assert code == 0, err
    r = json.loads(out)
    assert (
        r["condition"]["lat"] == {"value": 0.8, "unit": "rad"}
        and r["condition"]["earth"] == "WGS-84 rotating"
    )
    assert r["trim"]["phi"]["value"] < 0.0 and r["trim"]["residual_max"]["value"] < 1e-6  # Coriolis bank


def test_modes_json_has_every_mode_derivative_and_matrix() -> None:
    done = flightloop("modes", "navion", "--alt", "10", "--speed", str(176 * 0.3048), "--json",
                      "--tf", "theta/elevator", "--tf", "beta/rudder")  # fmt: skip
    assert done.returncode == 0, done.stderr
    data = json.loads(done.stdout)
    names = [m["name"] for m in data["modes"]]
    assert names == [
        "short period",
        "phugoid",
        "roll subsidence",
        "Dutch roll",
        "spiral",
        "height",
        "heading",
    ]
    sp = next(m for m in data["longitudinal_modes"] if m["name"] == "short period")
    assert sp["natural_frequency"]["unit"] == "rad/s" and sp["natural_frequency"]["value"] == pytest.approx(
        3.6, rel=0.05
    )
    assert sp["period"]["value"] == pytest.approx(2 * math.pi / sp["eigenvalue"]["imag"])
    assert {m["name"] for m in data["approximations"]} == {"short period", "phugoid", "roll subsidence",
                                                           "spiral", "Dutch roll"}  # fmt: skip
    assert (
        data["derivatives"]["Mq"]["unit"] == "1/s"
        and data["derivatives"]["Mq"]["nondimensional"] == "Cm_qhat"
    )
    assert [(t["output"], t["input"], t["unit"]) for t in data["transfer_functions"]] == [
        ("theta", "elevator", "rad/rad"), ("beta", "rudder", "rad/rad")]  # fmt: skip
    lin = data["linear_model"]
    n = len(lin["states"])
    assert lin["axes"] == "stability" and len(lin["A"]) == n and len(lin["B"][0]) == 4
    assert lin["states"][0] == {"name": "V", "unit": "m/s"}


def test_modes_table_of_the_f16(capsys: pytest.CaptureFixture) -> None:
    code, out, err = in_process(capsys, "modes", "f16")
    assert code == 0, err
    for text in ("short period", "phugoid", "Dutch roll", "roll subsidence", "spiral", "Cm_alpha",
                 "elevator_position lag", "Approximations", "theta/elevator [rad/rad]"):  # fmt: skip
        assert text in out


@pytest.mark.parametrize(
    ("args", "message"),
    [(["trim", "navion", "--speed", "90"], "throttle would exceed 1"),
     (["trim", "nosuch"], "unknown aircraft 'nosuch'"),
     (["trim", "navion", "--bank", "0.3", "--turn-rate", "0.1"], "not allowed with argument"),
     (["trim", "navion", "--alt", "abc"], "not a number: 'abc'"),
     (["trim", "navion", "--speed", "nan"], "must be finite"),
     (["trim", "navion", "--alt", "95000"], "outside the standard atmosphere"),
     (["trim", "f16_checkcase", "--ground"], "no landing gear"),
     (["trim", "c172", "--ground", "--speed", "50", "--bank", "0.1"], "--speed, --bank does not apply"),
     (["modes", "navion", "--tf", "theta"], "expected OUTPUT/INPUT"),
     (["modes", "navion", "--tf", "x/elevator"], "no output named 'x'"),
     (["modes", "navion", "--bank", "0.2", "--sideslip", "0.1"], "coordinated"),
     (["trim", "navion", "--lat", "0.8", "--bank", "0.1"], "not --bank")],
)  # fmt: skip
def test_bad_input_is_one_line_and_exit_2(
    capsys: pytest.CaptureFixture, args: list[str], message: str
) -> None:
    code, _out, err = in_process(capsys, *args)
    assert code == 2
    assert message in err
    assert len(err.strip().splitlines()) == 1


def test_impossible_trim_from_a_real_process() -> None:
    done = flightloop("modes", "navion", "--speed", "90")
    assert done.returncode == 2 and "throttle would exceed 1" in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1 and "Traceback" not in done.stderr


def test_help_says_si(capsys: pytest.CaptureFixture) -> None:
    for command in ("trim", "modes"):
        code, out, _err = in_process(capsys, command, "--help")
        assert code == 0
        text = " ".join(out.split())
        assert (
            "Options are SI" in text
            and "true airspeed, m/s" in text
            and "altitude above sea level, m" in text
        )
