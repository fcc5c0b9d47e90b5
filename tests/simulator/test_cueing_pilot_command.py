"""``flightloop cueing pilot``: the multimodal pilot's judgement of washouts on the command line."""

from __future__ import annotations

import json

import pytest

from simulator import cli


def test_pilot_judges_a_still_platform_as_no_motion(capsys: pytest.CaptureFixture[str]) -> None:
    """The neutral washout never moves the platform: the pilot learns M = 0 and flies exactly the
    no-motion run; one-to-one motion, felt through the 3°/s roll threshold, crosses over higher."""
    assert cli.main(["cueing", "pilot", "--algorithms", "neutral", "--seed", "3", "--json"]) == 0
    rows = {r["condition"]: r for r in json.loads(capsys.readouterr().out)}
    assert set(rows) == {"no motion", "one-to-one", "neutral"}
    still = rows.pop("no motion")
    assert rows["neutral"] == {**still, "condition": "neutral"}
    assert rows["one-to-one"]["crossover_rad_s"] > still["crossover_rad_s"] + 0.1
    assert rows["one-to-one"]["rate_threshold_radps"] == pytest.approx(0.0524, abs=1e-4)
    assert 0.25 < rows["one-to-one"]["threshold_gain"] < 0.6
    assert still["motion_gain"] == 0.0 and rows["one-to-one"]["motion_share"] == pytest.approx(1.0, abs=0.01)


def test_without_thresholds_one_to_one_motion_is_felt_in_full(capsys: pytest.CaptureFixture[str]) -> None:
    """``--no-thresholds``: the one-to-one pilot feels the motion in full and crosses over higher still."""
    assert (
        cli.main(["cueing", "pilot", "--algorithms", "neutral", "--seed", "3", "--json", "--no-thresholds"])
        == 0
    )
    rows = {r["condition"]: r for r in json.loads(capsys.readouterr().out)}
    full = rows["one-to-one"]
    assert full["rate_threshold_radps"] == 0.0 and full["threshold_gain"] == 1.0
    assert full["crossover_rad_s"] > rows["no motion"]["crossover_rad_s"] + 0.3


def test_a_stronger_disturbance_is_felt_more_of_the_time(capsys: pytest.CaptureFixture[str]) -> None:
    """``--disturbance-std 0.15`` (three times the default): the one-to-one pilot feels the motion above
    the roll threshold 75 % of the time (36 % at the default), and its table says the task's size."""
    assert cli.main(["cueing", "pilot", "--algorithms", "neutral", "--disturbance-std", "0.15"]) == 0
    out = capsys.readouterr().out
    assert "(disturbance 0.15 RMS)" in out and "rotation perception threshold" in out
    one_to_one = next(line for line in out.splitlines() if line.startswith("one-to-one")).split()
    assert 0.65 < float(one_to_one[10]) < 0.85  # the N column


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--visual-delay", "-0.1"], "--visual-delay -0.1: must be 0-1 s"),
        (["--algorithms", "wobble"], "unknown cueing algorithm 'wobble'"),
        (["--axis", "yaw"], "task axis 'yaw'"),
        (["--platform", "nope"], "unknown platform 'nope'"),
        (["--disturbance-std", "0"], "--disturbance-std 0.0: must be above 0"),
        (["--disturbance-std", "nan"], "--disturbance-std nan: must be above 0"),
    ],
)
def test_pilot_errors_are_named(args: list[str], message: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["cueing", "pilot", *args]) == 2
    assert message in capsys.readouterr().err
