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
