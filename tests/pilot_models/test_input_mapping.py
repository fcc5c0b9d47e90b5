"""Input mapping: dead zone, expo, trim and the stale-input fallback (properties with hypothesis)."""

import pytest
from hypothesis import given
from hypothesis import strategies as st

from pilot_models import input_mapping as im

mappings = st.builds(
    im.AxisMapping, dead_zone=st.floats(0, 0.5), expo=st.floats(0, 1), scale=st.floats(0.1, 1)
)
raw = st.floats(-1.5, 1.5)


@given(mappings, raw, st.floats(-0.5, 0.5))
def test_output_is_a_control_and_dead_zone_gives_the_trim(m: im.AxisMapping, r: float, trim: float) -> None:
    out = im.axis_to_control(m, r, trim)
    assert -1.0 <= out <= 1.0
    if abs(r) <= m.dead_zone:
        assert out == pytest.approx(trim)


@given(mappings, raw, raw)
def test_shaping_is_odd_and_monotone(m: im.AxisMapping, a: float, b: float) -> None:
    assert im.shape_axis(m, -a) == pytest.approx(-im.shape_axis(m, a))
    lo, hi = sorted((a, b))
    assert im.shape_axis(m, lo) <= im.shape_axis(m, hi) + 1e-12


@given(mappings)
def test_full_deflection_reaches_scale_and_edge_of_dead_zone_is_continuous(m: im.AxisMapping) -> None:
    assert im.shape_axis(m, 1.0) == pytest.approx(m.scale)
    assert abs(im.shape_axis(m, m.dead_zone + 1e-9)) < 1e-6


@given(st.lists(st.sampled_from([-1, 1]), max_size=200))
def test_trim_buttons_stay_within_the_limit(presses: list[int]) -> None:
    m = im.AxisMapping(trim_step=0.02, trim_limit=0.3)
    trim = 0.0
    for p in presses:
        trim = im.trim_button(m, trim, p)
        assert -0.3 <= trim <= 0.3


def test_stale_input_falls_back_to_autopilot_then_trim() -> None:
    human, trims, ap = (0.4, -0.2), (0.05, 0.0), (0.1, 0.1)
    assert im.select_controls(human, 0.1, trims, 0.5, ap) == im.ControlSelection(human, "human")
    assert im.select_controls(human, 0.6, trims, 0.5, ap) == im.ControlSelection(ap, "autopilot")
    assert im.select_controls(human, 0.6, trims, 0.5) == im.ControlSelection(trims, "trim")
    assert im.select_controls(None, 0.0, trims).source == "trim"


def test_bad_mapping_names_the_field() -> None:
    with pytest.raises(ValueError, match="dead_zone"):
        im.AxisMapping(dead_zone=1.5)
    with pytest.raises(ValueError, match="direction"):
        im.trim_button(im.AxisMapping(), 0.0, 2)
