"""DAVE-ML aircraft files (f16.toml): the library lists it, and broken files name the problem."""

from __future__ import annotations

from importlib import resources

import pytest

from simulator.aircraft import available_aircraft, load_aircraft, parse_aircraft
from simulator.daveml.aircraft import DaveMLAircraft


def f16_text() -> str:
    return resources.files("simulator").joinpath("data", "aircraft", "f16.toml").read_text()


def test_f16_is_in_the_library() -> None:
    assert {"f16", "navion"} <= set(available_aircraft())
    model = load_aircraft("F16")
    assert isinstance(model, DaveMLAircraft)
    assert model.key == "f16" and model.name.startswith("F-16")
    assert model.elevator_max_rad == pytest.approx(0.4363323129985824)
    assert model.trim_altitude_m == 3048.0


@pytest.mark.parametrize(
    ("old", "new", "pattern"),
    [
        ('aero = "F16_aero.dml"', 'aero = "missing.dml"', r"'f16\.toml'.*missing\.dml.*cannot read"),
        ('aero = "F16_aero.dml"', "aero = 3", r"daveml\.aero must be a file name"),
        (
            "cg_percent_mac = 25.0",
            "cg_percent_mac = -5.0",
            r"daveml\.cg_percent_mac must be a positive number",
        ),
        (
            "rudder_time_constant_s = 0.04950495049504951\n",
            "",
            r"missing key actuators\.rudder_time_constant_s",
        ),
        ("[limits]", "[limits]\nbogus = 1", r"unknown key\(s\) limits\.bogus"),
        ('aero = "F16_aero.dml"', 'aero = "F16_prop.dml"', r"'f16\.toml': a DAVE-ML file lacks the variable"),
    ],
)
def test_broken_daveml_aircraft_files_name_the_key(old: str, new: str, pattern: str) -> None:
    text = f16_text()
    assert old in text
    with pytest.raises(ValueError, match=pattern):
        parse_aircraft(text.replace(old, new), source="f16.toml", key="f16")
