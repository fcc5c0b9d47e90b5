"""The NED / body-FRD conversion of the 3D view, and the aeroplane mesh's orientation in it."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh

from web import scene
from web.aeroplane_mesh import NOSE_X_M, SPAN_M, aeroplane_mesh, aeroplane_parts, surface_rotation

CG = np.array([100.0, -50.0, -300.0])  # 300 m up (NED z down)


def _extreme(part_name: str, axis: int, sign: float) -> np.ndarray:
    """Body-FRD vertex of a part furthest along ``sign * axis``."""
    part = next(p for p in aeroplane_parts() if p.name == part_name)
    v = part.vertices.astype(np.float64)
    return v[np.argmax(sign * v[:, axis])]


def _nose() -> np.ndarray:
    """The foremost vertex of the whole aeroplane (body FRD)."""
    vertices = np.vstack([p.vertices for p in aeroplane_parts()]).astype(np.float64)
    return vertices[np.argmax(vertices[:, 0])]


def test_mesh_is_closed_and_sized() -> None:
    whole = aeroplane_mesh()
    lo, hi = whole.bounds
    assert hi[1] - lo[1] == pytest.approx(SPAN_M, abs=1e-4)
    assert hi[0] == pytest.approx(NOSE_X_M, abs=1e-4)
    assert 7.0 < hi[0] - lo[0] < 9.0
    for part in aeroplane_parts():
        m = trimesh.Trimesh(part.vertices, part.faces, process=False)
        assert m.is_watertight and m.is_winding_consistent and m.volume > 0, part.name


@pytest.mark.parametrize(
    ("heading_deg", "nose_dir"),
    [(0.0, (1, 0, 0)), (90.0, (0, 1, 0)), (180.0, (-1, 0, 0)), (-90.0, (0, -1, 0))],
)
def test_nose_points_along_heading(heading_deg: float, nose_dir: tuple[int, int, int]) -> None:
    q = scene.quaternion_from_euler(0.0, 0.0, math.radians(heading_deg))
    nose = scene.body_points_to_scene(_nose(), CG, q)[0]
    offset = nose - CG
    assert offset @ np.array(nose_dir) == pytest.approx(NOSE_X_M, abs=1e-4)
    psi = scene.heading_rad(q)
    assert math.cos(psi - math.radians(heading_deg)) == pytest.approx(1.0)


def test_fin_points_up_and_right_wing_is_right_when_level() -> None:
    q = scene.quaternion_from_euler(0.0, 0.0, 0.0)  # heading north: right is east
    fin_tip = scene.body_points_to_scene(_extreme("fin", 2, -1.0), CG, q)[0]
    right_tip = scene.body_points_to_scene(_extreme("wing_right", 1, +1.0), CG, q)[0]
    assert fin_tip[2] < CG[2] - 1.5  # up is NED -z: the fin is above the CG
    assert right_tip[1] == pytest.approx(CG[1] + SPAN_M / 2, abs=1e-4)  # east of the CG
    # In the browser, "up" is the scene's up direction.
    assert np.dot(fin_tip - CG, scene.UP_VECTOR) > 1.5
    assert scene.UP_DIRECTION == "-z"


def test_roll_right_puts_right_wing_down() -> None:
    q = scene.quaternion_from_euler(math.radians(30.0), 0.0, 0.0)
    right_tip = scene.body_points_to_scene(_extreme("wing_right", 1, +1.0), CG, q)[0]
    left_tip = scene.body_points_to_scene(_extreme("wing_left", 1, -1.0), CG, q)[0]
    assert right_tip[2] > CG[2] + 2.0 > left_tip[2]  # NED z down: right tip lower


def test_pitch_up_raises_nose() -> None:
    q = scene.quaternion_from_euler(0.0, math.radians(10.0), math.radians(90.0))
    nose = scene.body_points_to_scene(_nose(), CG, q)[0]
    assert nose[2] == pytest.approx(CG[2] - NOSE_X_M * math.sin(math.radians(10.0)), abs=1e-4)
    assert nose[1] > CG[1] + 3.0  # still east


def test_rotation_matrix_is_proper_and_matches_euler_axes() -> None:
    rng = np.random.default_rng(7)
    for _ in range(50):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        r = scene.rotation_matrix(q)
        assert np.allclose(r @ r.T, np.eye(3), atol=1e-12)
        assert np.linalg.det(r) == pytest.approx(1.0)
    # Scalar-first: a 90 deg yaw (about NED down) turns body x (north) into east.
    half = math.sqrt(0.5)
    assert np.allclose(scene.rotation_matrix((half, 0.0, 0.0, half)) @ (1, 0, 0), (0, 1, 0))


def test_bad_quaternions_and_positions_are_rejected() -> None:
    for bad in [(0.0, 0.0, 0.0, 0.0), (float("nan"), 0.0, 0.0, 1.0), (3.0, 0.0, 0.0, 0.0)]:
        with pytest.raises(ValueError):
            scene.normalised_quaternion(bad)
    with pytest.raises(ValueError):
        scene.scene_position((0.0, float("inf"), 0.0))


def test_chase_camera_is_behind_and_above() -> None:
    for heading_deg in (0.0, 90.0, 225.0):
        psi = math.radians(heading_deg)
        q = scene.quaternion_from_euler(math.radians(40.0), math.radians(5.0), psi)  # banked
        eye, target = scene.chase_camera(CG, q, distance_m=30.0, height_m=8.0)
        forward = np.array([math.cos(psi), math.sin(psi), 0.0])
        assert (eye - CG) @ forward == pytest.approx(-30.0)  # behind
        assert eye[2] == pytest.approx(CG[2] - 8.0)  # above (NED z down)
        assert (target - CG) @ forward > 0.0  # looking ahead of the aircraft


def test_cockpit_camera_looks_along_the_nose_from_the_pilots_eye() -> None:
    q = scene.quaternion_from_euler(math.radians(30.0), math.radians(10.0), math.radians(90.0))
    eye, target = scene.cockpit_camera(CG, q, eye_body_m=(1.0, 0.0, -0.75))
    nose = scene.body_points_to_scene([[NOSE_X_M, 0.0, 0.0]], CG, q)[0]
    view = (target - eye) / np.linalg.norm(target - eye)
    assert view == pytest.approx((nose - CG) / np.linalg.norm(nose - CG))  # along body x
    assert view[1] > 0.9 and view[2] == pytest.approx(-math.sin(math.radians(10.0)))  # east, 10° nose up
    assert eye == pytest.approx(scene.body_points_to_scene([[1.0, 0.0, -0.75]], CG, q)[0])


def test_orbit_camera_keeps_the_users_offset_and_follows_the_aircraft() -> None:
    eye, target = scene.orbit_camera(CG, eye_m=(10.0, 20.0, -5.0), target_m=(0.0, 0.0, 0.0))
    assert target == pytest.approx(CG)
    assert eye - target == pytest.approx((10.0, 20.0, -5.0))


def _turned_trailing_edge(part_name: str, deflection_rad: float) -> np.ndarray:
    """Where a control surface's rearmost vertex goes when it is turned by ``deflection_rad`` (body FRD)."""
    part = next(p for p in aeroplane_parts() if p.name == part_name)
    assert part.hinge is not None
    v = part.vertices.astype(np.float64)
    trailing = v[np.argmin(v[:, 0])]
    origin = np.asarray(part.hinge.origin_m)
    turned = scene.rotation_matrix(surface_rotation(part.hinge, deflection_rad)) @ (trailing - origin)
    return turned + origin - trailing


@pytest.mark.parametrize(
    ("part_name", "axis", "sign"),
    [
        ("elevator", 2, +1.0),  # positive elevator: trailing edge down (+z)
        ("aileron_right", 2, +1.0),  # positive aileron: right trailing edge down
        ("aileron_left", 2, -1.0),  # ... and left trailing edge up
        ("rudder", 1, -1.0),  # positive rudder: trailing edge left (−y)
    ],
)
def test_control_surfaces_turn_with_the_textbook_signs(part_name: str, axis: int, sign: float) -> None:
    moved = _turned_trailing_edge(part_name, math.radians(20.0))
    assert sign * moved[axis] > 0.05
    assert _turned_trailing_edge(part_name, 0.0) == pytest.approx(np.zeros(3), abs=1e-6)


def test_every_control_surface_is_hinged_to_a_control_field() -> None:
    from simulator.messages import Controls

    hinged = {p.name: p.hinge.control for p in aeroplane_parts() if p.hinge is not None}
    assert set(hinged) == {"elevator", "aileron_left", "aileron_right", "rudder"}
    assert set(hinged.values()) <= set(Controls.__struct_fields__)
