"""A procedural light aeroplane for the 3D view, built in body axes.

Frame and units: body FRD (x forward through the nose, y out of the right wing, z down), metres,
origin at the centre of gravity. So the fin points along body −z and, with the aircraft upright and
level, up in NED. Overall size: span 10.0 m, length about 8.2 m, height about 2.3 m.

Every part is the convex hull of a few stations (trimesh / qhull), so each is closed, with outward
normals and consistent winding, and has its own colour. The control surfaces (elevator, ailerons,
rudder) are parts of their own with a :class:`Hinge`: the viewer rotates them about their hinge lines
by the State's ``controls`` (:func:`surface_rotation`), with the textbook signs of
:class:`simulator.messages.Controls`.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import trimesh

SPAN_M = 10.0
"""Wing span, m."""

NOSE_X_M = 3.2
"""Body x of the nose tip, m (ahead of the CG)."""


@dataclass(frozen=True)
class Hinge:
    """The hinge line of a control surface and the control that turns it.

    A positive ``controls.<control>`` rotates the surface by that angle about ``axis`` (right-hand
    rule). The axes are chosen so the signs of :class:`simulator.messages.Controls` come out: the
    elevator's along +y, each aileron's outboard (right TE down, left TE up), the rudder's downwards
    (TE left).
    """

    origin_m: tuple[float, float, float]
    """A point of the hinge line, body FRD, m."""
    axis: tuple[float, float, float]
    """Unit vector along the hinge line, body FRD."""
    control: str
    """The :class:`simulator.messages.Controls` field that turns it, rad (e.g. ``elevator_rad``)."""


@dataclass(frozen=True)
class Part:
    """One coloured, closed mesh of the aeroplane, in body FRD metres."""

    name: str
    vertices: npt.NDArray[np.float32]
    """(V, 3) vertex positions, body FRD, m."""
    faces: npt.NDArray[np.uint32]
    """(F, 3) vertex indices per triangle, counter-clockwise seen from outside."""
    color: tuple[int, int, int]
    """RGB, 0..255."""
    hinge: Hinge | None = None
    """Set for a control surface."""


def _hull(name: str, points: npt.ArrayLike, color: tuple[int, int, int], hinge: Hinge | None = None) -> Part:
    mesh = trimesh.convex.convex_hull(np.asarray(points, dtype=np.float64))
    return Part(
        name=name,
        vertices=np.asarray(mesh.vertices, dtype=np.float32),
        faces=np.asarray(mesh.faces, dtype=np.uint32),
        color=color,
        hinge=hinge,
    )


def _hinge(start: tuple[float, float, float], end: tuple[float, float, float], control: str) -> Hinge:
    axis = np.subtract(end, start, dtype=np.float64)
    axis /= np.linalg.norm(axis)
    return Hinge(origin_m=start, axis=(float(axis[0]), float(axis[1]), float(axis[2])), control=control)


def surface_rotation(hinge: Hinge, deflection_rad: float) -> npt.NDArray[np.float64]:
    """Quaternion (w, x, y, z) that turns a surface about its hinge axis by ``deflection_rad``."""
    half = 0.5 * deflection_rad
    return np.array([np.cos(half), *(np.sin(half) * np.asarray(hinge.axis))])


def _ring(x: float, radius_y: float, radius_z: float, z_centre: float = 0.0, n: int = 16) -> np.ndarray:
    """An elliptic cross-section of the fuselage at body station ``x`` (m)."""
    angle = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    return np.column_stack([np.full(n, x), radius_y * np.cos(angle), z_centre + radius_z * np.sin(angle)])


def _slab(outline_xy: list[tuple[float, float]], z: float, thickness: float) -> np.ndarray:
    """A flat surface (wing, tailplane) from its planform in the body x-y plane, at height ``z``."""
    outline = np.asarray(outline_xy, dtype=np.float64)
    top = np.column_stack([outline, np.full(len(outline), z - thickness / 2)])
    bottom = np.column_stack([outline, np.full(len(outline), z + thickness / 2)])
    return np.vstack([top, bottom])


def _fin(outline_xz: list[tuple[float, float]], thickness: float) -> np.ndarray:
    """A vertical surface from its profile in the body x-z plane (z negative is up)."""
    outline = np.asarray(outline_xz, dtype=np.float64)
    n = len(outline)
    left = np.column_stack([outline[:, 0], np.full(n, -thickness / 2), outline[:, 1]])
    right = np.column_stack([outline[:, 0], np.full(n, thickness / 2), outline[:, 1]])
    return np.vstack([left, right])


def aeroplane_parts() -> list[Part]:
    """The aeroplane as coloured parts: fuselage, spinner, canopy, wing halves, ailerons, tailplane,
    elevator, fin, rudder (the control surfaces white, with their hinges).

    Low wing with a little dihedral, tapered; conventional tail. The nose tip is at
    ``(NOSE_X_M, 0, 0)``, the wing tips at ``y = ±SPAN_M / 2``, the fin tip at about ``z = −2.2``.
    """
    white = (235, 235, 240)
    blue = (30, 80, 190)
    red = (200, 35, 35)
    dark = (35, 40, 60)

    fuselage_stations = [
        _ring(NOSE_X_M - 0.35, 0.35, 0.35),
        _ring(2.5, 0.55, 0.6),
        _ring(1.5, 0.6, 0.7),
        _ring(-0.5, 0.55, 0.65),
        _ring(-3.0, 0.3, 0.35, z_centre=-0.1),
        _ring(-4.8, 0.12, 0.15, z_centre=-0.2),
    ]
    fuselage = _hull("fuselage", np.vstack(fuselage_stations), white)
    spinner = _hull("spinner", np.vstack([_ring(NOSE_X_M - 0.4, 0.3, 0.3), [[NOSE_X_M, 0.0, 0.0]]]), red)
    canopy = _hull(
        "canopy",
        np.vstack([_ring(x, 0.45, 0.35, z_centre=-0.55) for x in (1.6, 0.8, -0.2)]),
        dark,
    )

    half = SPAN_M / 2
    dihedral = np.tan(np.radians(4.0))
    root_z = 0.35  # low wing: below the fuselage centre line (z down)
    aileron_y = 2.2  # inboard end of the aileron, m from the centre line
    aileron_chord = 0.25  # fraction of the local chord

    def section(y: float) -> tuple[float, float, float, float]:
        """Leading edge x, trailing edge x, z and thickness of the wing at span station |y|, m."""
        f = abs(y) / half
        return 1.2 - 0.4 * f, -0.5 + 0.2 * f, root_z - dihedral * abs(y), 0.22 - 0.12 * f

    def hinge_x(y: float) -> float:
        le, te, _, _ = section(y)
        return te + aileron_chord * (le - te)

    def strip(y0: float, y1: float, front: str, back: str) -> np.ndarray:
        """The wing between span stations y0 and y1, chordwise from ``front`` to ``back`` (le/hinge/te)."""
        points = []
        for y in (y0, y1):
            le, te, z, t = section(y)
            x = {"le": le, "hinge": hinge_x(y), "te": te}
            points.append(_slab([(x[front], y), (x[back], y)], z, t))
        return np.vstack(points)

    def wing_half(sign: float) -> list[Part]:
        side = "right" if sign > 0 else "left"
        y_in, y_tip = sign * aileron_y, sign * half
        _, _, z_in, _ = section(aileron_y)
        _, _, z_tip, _ = section(half)
        hinge = _hinge(
            (hinge_x(aileron_y), y_in, z_in),
            (hinge_x(half), y_tip, z_tip),
            "aileron_rad",  # the axis points outboard, so +aileron: right TE down, left TE up
        )
        return [
            _hull(
                f"wing_{side}",
                np.vstack([strip(0.0, y_in, "le", "te"), strip(y_in, y_tip, "le", "hinge")]),
                blue,
            ),
            _hull(f"aileron_{side}", strip(y_in, y_tip, "hinge", "te"), white, hinge),
        ]

    elevator_hinge_x, tail_z = -4.5, -0.2
    tailplane = _hull(
        "tailplane",
        _slab(
            [(elevator_hinge_x, -1.8), (elevator_hinge_x, 1.8), (-3.9, 1.8), (-3.9, -1.8), (-3.4, 0.0)],
            tail_z,
            0.08,
        ),
        blue,
    )
    elevator = _hull(
        "elevator",
        _slab([(elevator_hinge_x, -1.8), (elevator_hinge_x, 1.8), (-4.9, 1.8), (-4.9, -1.8)], tail_z, 0.07),
        white,
        _hinge((elevator_hinge_x, -1.8, tail_z), (elevator_hinge_x, 1.8, tail_z), "elevator_rad"),
    )
    fin = _hull("fin", _fin([(-3.2, -0.3), (-4.55, -0.3), (-4.6, -2.2), (-4.35, -2.2)], 0.1), red)
    rudder = _hull(
        "rudder",
        _fin([(-4.55, -0.3), (-4.9, -0.3), (-4.95, -2.2), (-4.6, -2.2)], 0.09),
        white,
        _hinge((-4.6, 0.0, -2.2), (-4.55, 0.0, -0.3), "rudder_rad"),
    )
    return [fuselage, spinner, canopy, *wing_half(+1.0), *wing_half(-1.0), tailplane, elevator, fin, rudder]


def aeroplane_mesh() -> trimesh.Trimesh:
    """All parts as one uncoloured trimesh (body FRD, m), e.g. for tests or export."""
    meshes = [trimesh.Trimesh(vertices=p.vertices, faces=p.faces, process=False) for p in aeroplane_parts()]
    return trimesh.util.concatenate(meshes)


@functools.lru_cache(maxsize=32)
def mesh_scale(aircraft_key: str) -> tuple[float, str | None]:
    """How much to scale the mesh for a library aircraft (its wing span over :data:`SPAN_M`).

    Returns ``(scale, None)``, or ``(1.0, why)`` when the key is not a loadable library aircraft (the
    mesh is then drawn at its own 10 m span and ``why`` says so).
    """
    from simulator.aircraft import load_aircraft
    from simulator.airframe import wingspan_m

    try:
        span_m = wingspan_m(load_aircraft(aircraft_key))
    except ValueError as error:
        return 1.0, f"aircraft {aircraft_key!r} drawn at {SPAN_M:g} m span: {error}"
    return span_m / SPAN_M, None
