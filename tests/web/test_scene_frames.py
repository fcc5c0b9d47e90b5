"""The NED / body-FRD conversion of the 3D view, and the aeroplane meshes: size from the aircraft files,
orientation in the view, control surfaces turning with the textbook signs."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh
from scipy.spatial import ConvexHull

from simulator.aircraft import load_aircraft
from simulator.airframe import wingspan_m
from web import scene
from web.aeroplane_mesh import AIRCRAFT_CLASSES, AircraftMesh, aircraft_mesh, jet_fighter, surface_rotation

CG = np.array([100.0, -50.0, -300.0])  # 300 m up (NED z down)
MESH, _ = aircraft_mesh("navion")
NOSE_X_M, SPAN_M = MESH.nose_x_m, MESH.span_m


def _extreme(part_name: str, axis: int, sign: float, mesh: AircraftMesh = MESH) -> np.ndarray:
    """Body-FRD vertex of a part furthest along ``sign * axis``."""
    part = next(p for p in mesh.parts if p.name == part_name)
    v = part.vertices.astype(np.float64)
    return v[np.argmax(sign * v[:, axis])]


def _nose() -> np.ndarray:
    """The foremost vertex of the whole aeroplane (body FRD)."""
    vertices = np.vstack([p.vertices for p in MESH.parts]).astype(np.float64)
    return vertices[np.argmax(vertices[:, 0])]


def _planform_area_m2(mesh: AircraftMesh) -> float:
    """Area of the wing's panels and trailing-edge surfaces seen from above (they do not overlap)."""
    wing = [p for p in mesh.parts if p.name.startswith(("wing_", "aileron_", "flaperon_"))]
    return sum(ConvexHull(p.vertices[:, :2].astype(np.float64)).volume for p in wing)


@pytest.mark.parametrize("key", sorted(AIRCRAFT_CLASSES))
def test_each_library_aircraft_is_drawn_closed_at_its_own_size(key: str) -> None:
    """Span and wing area are the file's (the drawn wing runs to the centre line, as the reference area
    does; 1 %: the panels' dihedral and thickness); length the type's published figure."""
    mesh, note = aircraft_mesh(key)
    model = load_aircraft(key)
    kind, length_m, _ = AIRCRAFT_CLASSES[key]
    assert note is None and mesh.kind == kind
    lo, hi = mesh.whole().bounds
    assert hi[1] - lo[1] == pytest.approx(wingspan_m(model), abs=1e-4)
    assert hi[0] - lo[0] == pytest.approx(length_m, rel=0.01)
    assert hi[0] == pytest.approx(mesh.nose_x_m, abs=1e-4)
    assert _planform_area_m2(mesh) == pytest.approx(model.wing_area_m2, rel=0.01)
    for part in mesh.parts:
        m = trimesh.Trimesh(part.vertices, part.faces, process=False)
        assert m.is_watertight and m.is_winding_consistent and m.volume > 0, part.name


def test_every_library_aircraft_has_a_mesh_class() -> None:
    from simulator.aircraft import available_aircraft

    missing = set(available_aircraft()) - set(AIRCRAFT_CLASSES)
    assert not missing, f"add {sorted(missing)} to web.aeroplane_mesh.AIRCRAFT_CLASSES (class, length)"


def test_the_f16_is_a_jet_and_the_light_singles_have_propellers() -> None:
    names = {key: {p.name for p in aircraft_mesh(key)[0].parts} for key in AIRCRAFT_CLASSES}
    assert "propeller" in names["navion"] and "propeller" in names["c172"]
    assert "propeller" not in names["f16"] and {"nozzle", "intake", "fin"} <= names["f16"]
    assert sum(n.startswith("fin") for n in names["f16"]) == 1  # a single fin
    f16 = aircraft_mesh("f16")[0]
    tip_le = _extreme("wing_right_2", 1, +1.0, f16)  # swept: the tip is well aft of the root
    assert tip_le[0] < _extreme("wing_right_0", 0, +1.0, f16)[0] - 3.0
    c172_wing = _extreme("wing_right_0", 2, -1.0, aircraft_mesh("c172")[0])
    navion_wing = _extreme("wing_right_0", 2, -1.0, MESH)
    assert c172_wing[2] < -0.5 < 0.0 < navion_wing[2] + 0.3  # the C172's wing is on top, the Navion's low


def test_an_unknown_aircraft_is_a_generic_light_single_and_bad_sizes_are_refused() -> None:
    mesh, note = aircraft_mesh("test-circle")
    assert mesh.kind == "light_single" and "unknown aircraft 'test-circle'" in note
    with pytest.raises(ValueError, match="span_m must be a positive number"):
        jet_fighter(-1.0, 27.9, 15.0)
    with pytest.raises(ValueError, match="aspect ratio"):
        jet_fighter(9.0, 200.0, 15.0)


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
    right_tip = scene.body_points_to_scene(_extreme("wing_right_1", 1, +1.0), CG, q)[0]
    assert fin_tip[2] < CG[2] - 1.5  # up is NED -z: the fin is above the CG
    assert right_tip[1] == pytest.approx(CG[1] + SPAN_M / 2, abs=1e-4)  # east of the CG
    # In the browser, "up" is the scene's up direction.
    assert np.dot(fin_tip - CG, scene.UP_VECTOR) > 1.5
    assert scene.UP_DIRECTION == "-z"


def test_roll_right_puts_right_wing_down() -> None:
    q = scene.quaternion_from_euler(math.radians(30.0), 0.0, 0.0)
    right_tip = scene.body_points_to_scene(_extreme("wing_right_1", 1, +1.0), CG, q)[0]
    left_tip = scene.body_points_to_scene(_extreme("wing_left_1", 1, -1.0), CG, q)[0]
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
    eye, target, up = scene.cockpit_camera(CG, q, eye_body_m=(1.0, 0.0, -0.75))
    nose = scene.body_points_to_scene([[NOSE_X_M, 0.0, 0.0]], CG, q)[0]
    view = (target - eye) / np.linalg.norm(target - eye)
    assert view == pytest.approx((nose - CG) / np.linalg.norm(nose - CG))  # along body x
    assert view[1] > 0.9 and view[2] == pytest.approx(-math.sin(math.radians(10.0)))  # east, 10° nose up
    assert eye == pytest.approx(scene.body_points_to_scene([[1.0, 0.0, -0.75]], CG, q)[0])
    # Up is the body's up, square to the view: the camera banks with the aircraft. Heading east, banked
    # 30° right, up leans south (into the turn) by sin 30°; its upward part is cos 30° · cos 10°.
    assert np.linalg.norm(up) == pytest.approx(1.0) and up @ view == pytest.approx(0.0, abs=1e-12)
    assert up[0] == pytest.approx(-math.sin(math.radians(30.0)))
    assert up @ np.asarray(scene.UP_VECTOR) == pytest.approx(
        math.cos(math.radians(30.0)) * math.cos(math.radians(10.0))
    )
    right_wing = scene.body_points_to_scene([[0.0, 1.0, 0.0]], CG, q)[0] - CG
    assert up @ right_wing == pytest.approx(0.0, abs=1e-12) and right_wing[2] > 0.4  # the right wing is down


def test_orbit_camera_keeps_the_users_offset_and_follows_the_aircraft() -> None:
    eye, target = scene.orbit_camera(CG, eye_m=(10.0, 20.0, -5.0), target_m=(0.0, 0.0, 0.0))
    assert target == pytest.approx(CG)
    assert eye - target == pytest.approx((10.0, 20.0, -5.0))


def _turned_trailing_edge(mesh: AircraftMesh, part_name: str, deflection_rad: float) -> np.ndarray:
    """Where a control surface's rearmost vertex goes when it is turned by ``deflection_rad`` (body FRD)."""
    part = next(p for p in mesh.parts if p.name == part_name)
    assert part.hinge is not None
    v = part.vertices.astype(np.float64)
    trailing = v[np.argmin(v[:, 0])]
    origin = np.asarray(part.hinge.origin_m)
    turned = scene.rotation_matrix(surface_rotation(part.hinge, deflection_rad)) @ (trailing - origin)
    return turned + origin - trailing


SURFACES = {
    "navion": ("elevator", "aileron", "rudder"),
    "f16": ("stabilator_right", "flaperon", "rudder"),  # all-moving tail; flaperons for roll
}


@pytest.mark.parametrize("key", sorted(SURFACES))
@pytest.mark.parametrize(
    ("surface", "side", "axis", "sign"),
    [
        (0, "", 2, +1.0),  # positive elevator: trailing edge down (+z)
        (1, "_right", 2, +1.0),  # positive aileron: right trailing edge down
        (1, "_left", 2, -1.0),  # ... and left trailing edge up
        (2, "", 1, -1.0),  # positive rudder: trailing edge left (−y)
    ],
)
def test_control_surfaces_turn_with_the_textbook_signs(
    key: str, surface: int, side: str, axis: int, sign: float
) -> None:
    mesh, name = aircraft_mesh(key)[0], SURFACES[key][surface] + side
    moved = _turned_trailing_edge(mesh, name, math.radians(20.0))
    assert sign * moved[axis] > 0.05
    assert _turned_trailing_edge(mesh, name, 0.0) == pytest.approx(np.zeros(3), abs=1e-6)


@pytest.mark.parametrize("key", sorted(AIRCRAFT_CLASSES))
def test_every_control_surface_is_hinged_to_a_control_field(key: str) -> None:
    from simulator.messages import Controls

    hinged = {p.name: p.hinge.control for p in aircraft_mesh(key)[0].parts if p.hinge is not None}
    assert sorted(hinged.values()) == [
        "aileron_rad",
        "aileron_rad",
        *["elevator_rad"] * (len(hinged) - 3),
        "rudder_rad",
    ]
    assert set(hinged.values()) <= set(Controls.__struct_fields__)
