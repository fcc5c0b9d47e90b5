"""The motion platform as the 3D view draws it: stroke used, leg colours, legs and plates, placement."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cueing.kinematics import inverse_kinematics
from web import platform_view, scene

GEOMETRY = platform_view.geometry("moog_6dof2000e")


def test_stroke_used_is_zero_at_neutral_and_one_at_either_limit() -> None:
    g = GEOMETRY
    neutral, low, high = g.neutral_leg_length_m, g.leg_length_min_m, g.leg_length_max_m
    lengths = [neutral, low, high, (neutral + high) / 2, (neutral + low) / 2, high + 0.1]
    assert platform_view.stroke_used(g, lengths) == pytest.approx([0.0, 1.0, 1.0, 0.5, 0.5, 1.0])
    with pytest.raises(ValueError, match="6 finite numbers"):
        platform_view.stroke_used(g, [neutral] * 5)


def test_leg_colours_run_green_yellow_red() -> None:
    colours = platform_view.stroke_colours([0.0, 0.5, 1.0, 0.25, 2.0, -1.0])
    assert colours.dtype == np.uint8
    assert colours[:3].tolist() == [[40, 200, 80], [240, 200, 40], [230, 40, 30]]
    assert colours[3].tolist() == [140, 200, 60]  # half way to yellow
    assert (
        colours[4].tolist() == colours[2].tolist() and colours[5].tolist() == colours[0].tolist()
    )  # clipped


def test_drawn_legs_are_the_kinematics_legs_at_display_scale() -> None:
    pose = np.array([0.1, -0.05, 0.08, math.radians(5.0), math.radians(-8.0), math.radians(3.0)])
    segments = platform_view.leg_segments(GEOMETRY, pose).astype(np.float64)
    drawn = np.linalg.norm(segments[:, 1] - segments[:, 0], axis=1) / platform_view.DISPLAY_SCALE
    assert drawn == pytest.approx(inverse_kinematics(GEOMETRY, pose), abs=1e-6)
    assert segments[:, 0] == pytest.approx(platform_view.DISPLAY_SCALE * GEOMETRY.base_joints_m, abs=1e-6)
    # The top plate's frame carries the platform joints to the legs' upper ends.
    top = platform_view.top_position(pose) + platform_view.DISPLAY_SCALE * (
        GEOMETRY.platform_joints_m @ scene.rotation_matrix(scene.quaternion_from_euler(*pose[3:])).T
    )
    assert top == pytest.approx(segments[:, 1], abs=1e-5)


def test_plates_are_closed_and_the_base_below_the_top() -> None:
    import trimesh

    base, top = platform_view.base_plate(GEOMETRY), platform_view.top_plate(GEOMETRY)
    for part in (base, top):
        assert trimesh.Trimesh(part.vertices, part.faces, process=False).is_watertight
    assert base.vertices[:, 2].min() > top.vertices[:, 2].max()  # z down: the base is lower


@pytest.mark.parametrize("heading_deg", [0.0, 90.0, 225.0])
def test_the_platform_stands_right_of_the_aircraft_turned_to_its_heading(heading_deg: float) -> None:
    psi = math.radians(heading_deg)
    position = np.array([100.0, 50.0, -300.0])
    q = scene.quaternion_from_euler(math.radians(40.0), math.radians(10.0), psi)  # banked and pitched
    where = platform_view.placement(position, q, span_m=10.0)
    right = np.array([-math.sin(psi), math.cos(psi), 0.0])
    assert where.position_m - position == pytest.approx((5.0 + platform_view.SIDE_GAP_M) * right)
    forward = scene.rotation_matrix(where.wxyz) @ np.array([1.0, 0.0, 0.0])
    assert forward == pytest.approx([math.cos(psi), math.sin(psi), 0.0])  # level, along the heading
