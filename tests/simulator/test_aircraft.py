"""Aircraft files: the shipped Navion, unknown names, malformed files."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import pytest

from simulator.aircraft import (
    FixedWingModel,
    UnknownAircraftError,
    available_aircraft,
    load_aircraft,
    load_aircraft_file,
    parse_aircraft,
)
from simulator.airframe import derivatives
from simulator.gear import rest_deflections
from simulator.messages import Controls
from simulator.trim import level_state


def navion_text() -> str:
    return (
        resources.files("simulator").joinpath("data").joinpath("aircraft").joinpath("navion.toml").read_text()
    )


def test_navion_is_available_and_converted_to_si() -> None:
    assert "navion" in available_aircraft()
    model = load_aircraft("navion")
    assert isinstance(model, FixedWingModel)
    assert model.mass_kg == pytest.approx(2750 * 0.45359237, rel=1e-6)
    assert model.wing_area_m2 == pytest.approx(184 * 0.3048**2, rel=1e-6)
    assert model.span_m == pytest.approx(33.4 * 0.3048, rel=1e-6)
    assert model.chord_m == pytest.approx(5.7 * 0.3048, rel=1e-6)
    slug_ft2 = 14.59390294 * 0.3048**2
    assert model.iyy_kgm2 == pytest.approx(3000 * slug_ft2, rel=1e-6)
    # The polar reproduces Nelson's CD and dCD/dα at the reference lift coefficient.
    cl = model.cl0_nd
    assert model.cd_p_nd + model.cd_k_nd * cl * cl == pytest.approx(0.05, rel=1e-5)
    assert 2 * model.cd_k_nd * cl * model.cl_alpha_per_rad == pytest.approx(0.33, rel=1e-5)
    assert load_aircraft("Navion") == model


def test_unknown_aircraft_lists_available() -> None:
    with pytest.raises(UnknownAircraftError, match="navion") as info:
        load_aircraft("concorde")
    assert "concorde" in str(info.value)
    assert isinstance(info.value, ValueError)


def test_missing_key_is_named(tmp_path: Path) -> None:
    path = tmp_path / "broken.toml"
    path.write_text(navion_text().replace("cm_alpha_per_rad = -0.683\n", ""))
    with pytest.raises(ValueError, match=r"broken\.toml.*missing key aero\.cm_alpha_per_rad"):
        load_aircraft_file(path)


def test_bad_value_is_named() -> None:
    text = navion_text().replace("span_m = 10.18032", 'span_m = "wide"')
    with pytest.raises(ValueError, match=r"geometry\.span_m must be a number"):
        parse_aircraft(text, source="x.toml")
    text = navion_text().replace("mass_kg = 1247.379", "mass_kg = -1.0")
    with pytest.raises(ValueError, match=r"mass\.mass_kg = -1.0 is out of range \(must be positive\)"):
        parse_aircraft(text, source="x.toml")


def test_unknown_key_and_invalid_toml() -> None:
    text = navion_text().replace("cl0_nd = 0.41", "cl0_nd = 0.41\ncl_zero = 1.0")
    with pytest.raises(ValueError, match=r"unknown key\(s\) aero\.cl_zero"):
        parse_aircraft(text, source="x.toml")
    with pytest.raises(ValueError, match=r"'x\.toml' is not valid TOML"):
        parse_aircraft("mass_kg = = 3", source="x.toml")


def test_optional_keys_default() -> None:
    text = navion_text().replace("ixz_kgm2 = 0.0\n", "").replace("trim_tas_mps = 53.6\n", "")
    model = parse_aircraft(text)
    assert model.ixz_kgm2 == 0.0
    assert model.trim_tas_mps == 53.6


def test_thrust_laws_constant_thrust_or_constant_power() -> None:
    """The Navion's thrust does not change with speed; the constant-power law (the other choice) gives
    T = η P / sqrt(V² + Vs²); giving keys of both laws is refused."""
    constant_thrust = load_aircraft("navion")
    power_text = navion_text().replace(
        "max_thrust_n = 2240.0", "max_power_w = 150000.0\nprop_efficiency_nd = 0.8\nstatic_speed_mps = 15.0"
    )
    constant_power = parse_aircraft(power_text, source="power.toml")
    full = Controls(elevator_rad=0.0, aileron_rad=0.0, rudder_rad=0.0, throttle=1.0)
    idle = Controls(elevator_rad=0.0, aileron_rad=0.0, rudder_rad=0.0, throttle=0.0)

    def thrust_n(model: FixedWingModel, tas_mps: float) -> float:  # from u̇ at zero α, full minus idle
        x = level_state(500.0, tas_mps, 0.0) + rest_deflections(model.gear)
        return (derivatives(model, x, full)[3] - derivatives(model, x, idle)[3]) * model.mass_kg

    lapse = (0.9529 - 0.117) / 0.883  # σ at 500 m (US 1976: ρ 1.1673 / 1.225)
    assert thrust_n(constant_thrust, 30.0) == pytest.approx(2240.0 * lapse, rel=1e-3)
    assert thrust_n(constant_thrust, 70.0) == pytest.approx(thrust_n(constant_thrust, 30.0), rel=1e-12)
    expected = 0.8 * 150e3 * lapse / (70.0**2 + 15.0**2) ** 0.5
    assert thrust_n(constant_power, 70.0) == pytest.approx(expected, rel=1e-3)
    with pytest.raises(ValueError, match=r"either max_thrust_n \(constant thrust\) or max_power_w"):
        parse_aircraft(power_text.replace("[propulsion]", "[propulsion]\nmax_thrust_n = 1.0"), source="x")
