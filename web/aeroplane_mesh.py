"""Procedural aeroplanes for the 3D view, one per aircraft class, built in body axes at true size.

Frame and units: body FRD (x forward through the nose, y out of the right wing, z down), metres,
origin at the centre of gravity, which sits at the quarter chord of the wing's mean aerodynamic chord.
So the fin points along body −z and, with the aircraft upright and level, up in NED.

Two classes (:data:`AIRCRAFT_CLASSES` says which library aircraft is which):

* a **light single** (:func:`light_single`): straight tapered wing (low, or high for the C172) with a
  little dihedral, propeller and spinner, cabin, conventional tail; ailerons, elevator, rudder;
* a **jet fighter** (:func:`jet_fighter`, the F-16): cropped delta wing (40° leading-edge sweep,
  straight trailing edge) with leading-edge extensions, chin intake, bubble canopy, single fin, nozzle,
  no propeller; flaperons, an all-moving tail (stabilator), rudder.

Each is sized from the aircraft's own data: the wing's span and planform area are the file's
reference span and wing area (``simulator.aircraft.load_aircraft``; the F-16's from its DAVE-ML
aero file), so the drawn wing (centre line to tip) has exactly that area; the length, which no aircraft
file holds, is the type's published overall length (:data:`AIRCRAFT_CLASSES`); the rest (fuselage, tail)
is in proportion to it.

Every part is the convex hull of a few stations (trimesh / qhull), so each is closed, with outward
normals and consistent winding, and has its own colour. The control surfaces are parts of their own
with a :class:`Hinge`: the viewer rotates them about their hinge lines by the State's ``controls``
(:func:`surface_rotation`), with the textbook signs of :class:`simulator.messages.Controls`.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
import numpy.typing as npt
import trimesh

Kind = Literal["light_single", "jet_fighter"]

AIRCRAFT_CLASSES: dict[str, tuple[Kind, float, bool]] = {
    "navion": ("light_single", 8.38, False),  # Ryan Navion: length 27 ft 6 in, low wing
    "c172": ("light_single", 8.28, True),  # Cessna 172 (172P): length 27 ft 2 in, high wing
    "f16": ("jet_fighter", 15.06, False),  # F-16A/C: length 49 ft 5 in (USAF fact sheet)
    "f16_checkcase": ("jet_fighter", 15.06, False),  # the same F-16 with NASA's check-case surfaces
}
"""Library aircraft key -> (mesh class, overall length m, high wing). Lengths are the types' published
figures (manufacturer / USAF data), not in the aircraft files, which describe aerodynamics."""

GENERIC = ("light_single", 10.0, 15.0, 8.15)
"""What an unknown aircraft is drawn as: (class, span m, wing area m², length m)."""

PILOT_EYE_AHEAD_M = 2.0
"""The cockpit camera's eye sits this far ahead of the nose tip (and 0.3 m above the nose's axis). The
browser applies the camera (which banks with the aircraft) and the aircraft's pose as separate updates,
so an eye on the canopy would see the canopy's own faces whenever the two are a frame apart; ahead of
the nose nothing of the aircraft is in it. 2 m, not less: on a loaded host (a fresh-session test
run) a camera 0.5 m ahead lagged into the nose at 60 m/s (screenshot: the inside of
the spinner); 2 m leaves 30 ms of lag at that speed."""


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


@dataclass(frozen=True)
class AircraftMesh:
    """An aeroplane to draw: its parts (body FRD, m, at true size) and the figures it was built from."""

    kind: Kind
    span_m: float
    wing_area_m2: float
    length_m: float
    nose_x_m: float
    """Body x of the nose tip (propeller spinner or radome), m."""
    parts: tuple[Part, ...]

    @property
    def pilot_eye_m(self) -> tuple[float, float, float]:
        """The cockpit camera's eye, body FRD, m (see :data:`PILOT_EYE_AHEAD_M`)."""
        return (self.nose_x_m + PILOT_EYE_AHEAD_M, 0.0, -0.3)

    def whole(self) -> trimesh.Trimesh:
        """All parts as one uncoloured trimesh (body FRD, m), e.g. for tests or export."""
        meshes = [trimesh.Trimesh(vertices=p.vertices, faces=p.faces, process=False) for p in self.parts]
        return trimesh.util.concatenate(meshes)


def _hull(name: str, points: npt.ArrayLike, color: tuple[int, int, int], hinge: Hinge | None = None) -> Part:
    mesh = trimesh.convex.convex_hull(np.asarray(points, dtype=np.float64))
    return Part(
        name=name,
        vertices=np.asarray(mesh.vertices, dtype=np.float32),
        faces=np.asarray(mesh.faces, dtype=np.uint32),
        color=color,
        hinge=hinge,
    )


def _hinge(start: npt.ArrayLike, end: npt.ArrayLike, control: str) -> Hinge:
    start = np.asarray(start, dtype=np.float64)
    axis = np.asarray(end, dtype=np.float64) - start
    axis /= np.linalg.norm(axis)
    return Hinge(
        origin_m=(float(start[0]), float(start[1]), float(start[2])),
        axis=(float(axis[0]), float(axis[1]), float(axis[2])),
        control=control,
    )


def surface_rotation(hinge: Hinge, deflection_rad: float) -> npt.NDArray[np.float64]:
    """Quaternion (w, x, y, z) that turns a surface about its hinge axis by ``deflection_rad``."""
    half = 0.5 * deflection_rad
    return np.array([np.cos(half), *(np.sin(half) * np.asarray(hinge.axis))])


def _ring(x: float, radius_y: float, radius_z: float, z_centre: float = 0.0, n: int = 16) -> np.ndarray:
    """An elliptic cross-section of the fuselage at body station ``x`` (m)."""
    angle = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    return np.column_stack([np.full(n, x), radius_y * np.cos(angle), z_centre + radius_z * np.sin(angle)])


def _slab(
    outline_xy: npt.ArrayLike, z: float | npt.ArrayLike, thickness: float | npt.ArrayLike
) -> np.ndarray:
    """A flat surface from its planform in the body x-y plane, at height(s) ``z``, thickness(es)."""
    outline = np.asarray(outline_xy, dtype=np.float64).reshape(-1, 2)
    z = np.broadcast_to(np.asarray(z, dtype=np.float64), len(outline))
    t = np.broadcast_to(np.asarray(thickness, dtype=np.float64), len(outline))
    return np.vstack([np.column_stack([outline, z - t / 2]), np.column_stack([outline, z + t / 2])])


def _fin(outline_xz: npt.ArrayLike, thickness: float) -> np.ndarray:
    """A vertical surface from its profile in the body x-z plane (z negative is up)."""
    outline = np.asarray(outline_xz, dtype=np.float64)
    n = len(outline)
    left = np.column_stack([outline[:, 0], np.full(n, -thickness / 2), outline[:, 1]])
    right = np.column_stack([outline[:, 0], np.full(n, thickness / 2), outline[:, 1]])
    return np.vstack([left, right])


@dataclass(frozen=True)
class _Wing:
    """A tapered wing half's planform: chord and leading edge along the span (body FRD, m)."""

    span_m: float
    area_m2: float
    taper: float
    le_sweep_rad: float
    z_root_m: float
    dihedral_rad: float
    thickness_ratio: float

    @property
    def root_chord_m(self) -> float:
        """Centre-line chord that gives the wing its area: S = b (c_r + c_t) / 2."""
        return 2.0 * self.area_m2 / (self.span_m * (1.0 + self.taper))

    @property
    def le_root_x_m(self) -> float:
        """Body x of the root leading edge that puts the MAC's quarter chord at the CG (x = 0)."""
        lam, cr = self.taper, self.root_chord_m
        mac = 2.0 / 3.0 * cr * (1.0 + lam + lam * lam) / (1.0 + lam)
        y_mac = self.span_m / 6.0 * (1.0 + 2.0 * lam) / (1.0 + lam)
        return math.tan(self.le_sweep_rad) * y_mac + 0.25 * mac

    def chord_m(self, y: float) -> float:
        return self.root_chord_m * (1.0 - (1.0 - self.taper) * abs(y) / (self.span_m / 2))

    def le_x_m(self, y: float) -> float:
        return self.le_root_x_m - math.tan(self.le_sweep_rad) * abs(y)

    def z_m(self, y: float) -> float:
        return self.z_root_m - math.tan(self.dihedral_rad) * abs(y)

    def x_at(self, y: float, fraction: float) -> float:
        """Body x of the point ``fraction`` of the chord behind the leading edge at span station y."""
        return self.le_x_m(y) - fraction * self.chord_m(y)

    def strip(self, y0: float, y1: float, front: float, back: float) -> np.ndarray:
        """The wing between span stations y0 and y1 and chord fractions ``front`` to ``back``."""
        points = []
        for y in (y0, y1):
            outline = [(self.x_at(y, front), y), (self.x_at(y, back), y)]
            points.append(_slab(outline, self.z_m(y), self.thickness_ratio * self.chord_m(y)))
        return np.vstack(points)

    def surface_hinge(self, y0: float, y1: float, fraction: float, control: str) -> Hinge:
        """The hinge line at chord ``fraction`` from y0 to y1 (outboard: the aileron sign convention)."""
        return _hinge(
            (self.x_at(y0, fraction), y0, self.z_m(y0)), (self.x_at(y1, fraction), y1, self.z_m(y1)), control
        )


Surface = tuple[tuple[int, int, int], str, float]
"""A control surface along a trailing edge: colour, the control that turns it, its chord fraction."""


def _wing_half(
    wing: _Wing,
    sign: float,
    y_in: float,
    y_out: float,
    name: str,
    color: tuple[int, int, int],
    surface: Surface,
) -> list[Part]:
    """One wing half (``sign`` +1 right, −1 left) as convex panels, with a control surface at the trailing
    edge from span station ``y_in`` to ``y_out`` (|y|, m), hinged at chord fraction 1 − surface chord."""
    side = "right" if sign > 0 else "left"
    surface_color, control, chord_fraction = surface
    hinge_at = 1.0 - chord_fraction
    tip = wing.span_m / 2
    panels = [(0.0, y_in, 1.0), (y_in, y_out, hinge_at), (y_out, tip, 1.0)]
    parts = [
        _hull(f"wing_{side}_{k}", wing.strip(sign * a, sign * b, 0.0, back), color)
        for k, (a, b, back) in enumerate(panels)
        if b - a > 1e-6
    ]
    hinge = wing.surface_hinge(sign * y_in, sign * y_out, hinge_at, control)
    parts.append(
        _hull(f"{name}_{side}", wing.strip(sign * y_in, sign * y_out, hinge_at, 1.0), surface_color, hinge)
    )
    return parts


def light_single(
    span_m: float, wing_area_m2: float, length_m: float, high_wing: bool = False
) -> AircraftMesh:
    """A light single-engine aeroplane: straight tapered wing (taper 0.55, 4° dihedral; low, or high on
    top of the cabin), spinner and two-blade propeller, cabin, conventional tail, in proportion to
    ``length_m`` (fuselage and tail) and ``span_m`` (tailplane span 36 % of it)."""
    _check_size(span_m, wing_area_m2, length_m)
    k = length_m / 8.15  # the proportions below are those of an 8.15 m aeroplane (nose to rudder)
    white, blue, red, dark = (235, 235, 240), (30, 80, 190), (200, 35, 35), (35, 40, 60)
    nose_x = 3.2 * k
    fuselage = _hull(
        "fuselage",
        np.vstack(
            [
                _ring(nose_x - 0.35 * k, 0.35 * k, 0.35 * k),
                _ring(2.5 * k, 0.55 * k, 0.6 * k),
                _ring(1.5 * k, 0.6 * k, 0.7 * k),
                _ring(-0.5 * k, 0.55 * k, 0.65 * k),
                _ring(-3.0 * k, 0.3 * k, 0.35 * k, z_centre=-0.1 * k),
                _ring(-4.8 * k, 0.12 * k, 0.15 * k, z_centre=-0.2 * k),
            ]
        ),
        white,
    )
    spinner = _hull("spinner", np.vstack([_ring(nose_x - 0.4 * k, 0.3 * k, 0.3 * k), [[nose_x, 0, 0]]]), red)
    blade = 0.95 * k
    propeller = _hull(  # two blades, still (a blur would need a texture)
        "propeller",
        [
            [nose_x - 0.28 * k + dx, dy, z]
            for dx in (0.0, 0.05 * k)
            for dy in (-0.07 * k, 0.07 * k)
            for z in (-blade, blade)
        ],
        dark,
    )
    canopy = _hull(
        "canopy",
        np.vstack([_ring(x * k, 0.45 * k, 0.35 * k, z_centre=-0.55 * k) for x in (1.6, 0.8, -0.2)]),
        dark,
    )
    wing = _Wing(
        span_m=span_m,
        area_m2=wing_area_m2,
        taper=0.55,
        le_sweep_rad=0.0,
        z_root_m=(-0.78 if high_wing else 0.35) * k,
        dihedral_rad=math.radians(1.5 if high_wing else 4.0),
        thickness_ratio=0.13,
    )
    ailerons = (white, "aileron_rad", 0.25)
    wings = [
        *_wing_half(wing, +1.0, 0.44 * span_m / 2, span_m / 2, "aileron", blue, ailerons),
        *_wing_half(wing, -1.0, 0.44 * span_m / 2, span_m / 2, "aileron", blue, ailerons),
    ]
    half_tail = 0.18 * span_m
    hinge_x, tail_z = -4.5 * k, -0.2 * k
    tailplane = _hull(
        "tailplane",
        _slab([(hinge_x, -half_tail), (hinge_x, half_tail), (-3.9 * k, half_tail), (-3.9 * k, -half_tail),
               (-3.4 * k, 0.0)], tail_z, 0.08 * k),
        blue,
    )  # fmt: skip
    elevator = _hull(
        "elevator",
        _slab([(hinge_x, -half_tail), (hinge_x, half_tail), (-4.9 * k, half_tail), (-4.9 * k, -half_tail)],
              tail_z, 0.07 * k),
        white,
        _hinge((hinge_x, -half_tail, tail_z), (hinge_x, half_tail, tail_z), "elevator_rad"),
    )  # fmt: skip
    fin_profile = [(-3.2, -0.3), (-4.55, -0.3), (-4.6, -2.2), (-4.35, -2.2)]
    fin = _hull("fin", _fin(np.multiply(fin_profile, k), 0.1 * k), red)
    rudder_profile = [(-4.55, -0.3), (-4.9, -0.3), (-4.95, -2.2), (-4.6, -2.2)]
    rudder = _hull(
        "rudder",
        _fin(np.multiply(rudder_profile, k), 0.09 * k),
        white,
        _hinge((-4.6 * k, 0.0, -2.2 * k), (-4.55 * k, 0.0, -0.3 * k), "rudder_rad"),
    )
    parts = (fuselage, spinner, propeller, canopy, *wings, tailplane, elevator, fin, rudder)
    return AircraftMesh("light_single", span_m, wing_area_m2, length_m, nose_x, parts)


def jet_fighter(span_m: float, wing_area_m2: float, length_m: float) -> AircraftMesh:
    """A single-engine jet fighter in the F-16's arrangement: cropped delta wing (taper 0.23, 40° leading
    edge sweep, 4 % thick, mid-mounted, no dihedral) with flaperons, leading-edge extensions, chin
    intake, bubble canopy, all-moving tail (40° sweep, 10° anhedral), single fin with rudder, nozzle, in
    proportion to ``length_m`` (the proportions are those of the 15.06 m F-16)."""
    _check_size(span_m, wing_area_m2, length_m)
    s = length_m / 15.06
    grey, dark_grey, light = (150, 158, 168), (112, 120, 132), (196, 202, 210)
    canopy_tint, nozzle_dark = (70, 62, 35), (45, 45, 50)
    nose_x, tail_x = 0.55 * length_m, -0.45 * length_m

    def at(d: float) -> float:  # body x of a station ``d`` m (F-16 scale) behind the nose
        return nose_x - d * s

    fuselage = _hull(
        "fuselage",
        np.vstack(
            [
                [[nose_x, 0.0, 0.0]],
                _ring(at(1.0), 0.28 * s, 0.28 * s),
                _ring(at(2.6), 0.52 * s, 0.55 * s),
                _ring(at(5.0), 0.8 * s, 0.72 * s),
                _ring(at(10.0), 0.8 * s, 0.72 * s),
                _ring(at(14.2), 0.55 * s, 0.55 * s, z_centre=-0.05 * s),
            ]
        ),
        grey,
    )
    nozzle = _hull(
        "nozzle",
        np.vstack(
            [_ring(at(14.1), 0.5 * s, 0.5 * s, -0.05 * s), _ring(tail_x, 0.43 * s, 0.43 * s, -0.05 * s)]
        ),
        nozzle_dark,
    )
    intake = _hull(
        "intake",
        np.vstack([_ring(at(x), 0.5 * s, 0.3 * s, z_centre=0.75 * s) for x in (4.6, 5.2, 9.0)]),
        dark_grey,
    )
    canopy = _hull(
        "canopy",
        np.vstack([_ring(at(x), r * s, 0.35 * s, z_centre=-0.55 * s) for x, r in ((2.4, 0.15), (3.4, 0.38),
                                                                                  (4.6, 0.36), (5.8, 0.12))]),
        canopy_tint,
    )  # fmt: skip
    wing = _Wing(
        span_m=span_m,
        area_m2=wing_area_m2,
        taper=0.23,
        le_sweep_rad=math.radians(40.0),
        z_root_m=0.0,
        dihedral_rad=0.0,
        thickness_ratio=0.04,
    )
    flaperons = (light, "aileron_rad", 0.22)
    side = 0.8 * s  # fuselage half width
    wings = [
        *_wing_half(wing, +1.0, side, 0.72 * span_m / 2, "flaperon", dark_grey, flaperons),
        *_wing_half(wing, -1.0, side, 0.72 * span_m / 2, "flaperon", dark_grey, flaperons),
    ]
    lex_y = 1.5 * s
    lex = [
        _hull(
            f"lex_{name}",
            _slab([(at(5.2), sign * 0.6 * s), (wing.le_x_m(lex_y), sign * lex_y),
                   (wing.x_at(lex_y, 0.3), sign * lex_y), (wing.le_root_x_m - 1.0 * s, sign * 0.6 * s)], 0.0,
                  0.08 * s),
            dark_grey,
        )
        for name, sign in (("right", 1.0), ("left", -1.0))
    ]  # fmt: skip
    stab_half, stab_root, stab_tip = 2.79 * s, 2.3 * s, 0.85 * s
    stab_le, stab_z, anhedral = at(11.6), 0.05 * s, math.tan(math.radians(10.0))
    sweep = math.tan(math.radians(40.0))
    pivot_x = stab_le - 0.45 * stab_root
    stabilators = [
        _hull(
            f"stabilator_{name}",
            _slab([(stab_le, sign * 0.55 * s), (stab_le - stab_root, sign * 0.55 * s),
                   (stab_le - sweep * stab_half, sign * stab_half),
                   (stab_le - sweep * stab_half - stab_tip, sign * stab_half)],
                  [stab_z, stab_z, stab_z + anhedral * stab_half, stab_z + anhedral * stab_half], 0.1 * s),
            light,
            _hinge((pivot_x, 0.0, stab_z), (pivot_x, 1.0, stab_z), "elevator_rad"),  # all-moving
        )
        for name, sign in (("right", 1.0), ("left", -1.0))
    ]  # fmt: skip
    fin_base, fin_top = -0.7 * s, -3.6 * s
    fin_le_root, fin_le_tip = at(9.6), at(9.6) - math.tan(math.radians(47.0)) * (fin_base - fin_top)
    fin_tip_chord, hinge_fraction = 1.2 * s, 0.7

    def fin_x(le: float, chord: float, fraction: float) -> float:
        return le - fraction * chord

    fin_root_chord = fin_le_root - at(13.9)
    fin = _hull(
        "fin",
        _fin([(fin_le_root, fin_base), (fin_x(fin_le_root, fin_root_chord, hinge_fraction), fin_base),
              (fin_x(fin_le_tip, fin_tip_chord, hinge_fraction), fin_top), (fin_le_tip, fin_top)], 0.12 * s),
        grey,
    )  # fmt: skip
    rudder_bottom = -1.0 * s
    frac = (rudder_bottom - fin_base) / (fin_top - fin_base)
    le_b = fin_le_root + frac * (fin_le_tip - fin_le_root)
    chord_b = fin_root_chord + frac * (fin_tip_chord - fin_root_chord)
    hinge_bottom = (fin_x(le_b, chord_b, hinge_fraction), 0.0, rudder_bottom)
    hinge_top = (fin_x(fin_le_tip, fin_tip_chord, hinge_fraction), 0.0, fin_top)
    rudder = _hull(
        "rudder",
        _fin([hinge_bottom[::2], (fin_x(le_b, chord_b, 1.0), rudder_bottom),
              (fin_x(fin_le_tip, fin_tip_chord, 1.0), fin_top), hinge_top[::2]], 0.1 * s),
        light,
        _hinge(hinge_top, hinge_bottom, "rudder_rad"),
    )  # fmt: skip
    parts = (fuselage, nozzle, intake, canopy, *wings, *lex, *stabilators, fin, rudder)
    return AircraftMesh("jet_fighter", span_m, wing_area_m2, length_m, nose_x, parts)


def _check_size(span_m: float, wing_area_m2: float, length_m: float) -> None:
    for name, value in (("span_m", span_m), ("wing_area_m2", wing_area_m2), ("length_m", length_m)):
        if not (math.isfinite(value) and value > 0.0):
            raise ValueError(f"aeroplane mesh: {name} must be a positive number, got {value!r}")
    aspect = span_m * span_m / wing_area_m2
    if not 1.5 <= aspect <= 15.0:
        raise ValueError(f"aeroplane mesh: aspect ratio {aspect:.2f} (span² / area) is outside 1.5..15")


def build(
    kind: Kind, span_m: float, wing_area_m2: float, length_m: float, high_wing: bool = False
) -> AircraftMesh:
    """The mesh of class ``kind`` at this size (m, m²)."""
    if kind == "jet_fighter":
        return jet_fighter(span_m, wing_area_m2, length_m)
    return light_single(span_m, wing_area_m2, length_m, high_wing)


@functools.lru_cache(maxsize=32)
def aircraft_mesh(aircraft_key: str | None) -> tuple[AircraftMesh, str | None]:
    """The mesh for a library aircraft (``State.aircraft`` / ``RunInfo.aircraft``) and a note.

    Returns ``(mesh, None)`` for a library aircraft of :data:`AIRCRAFT_CLASSES`, built at its reference
    span and wing area and its published length; otherwise the generic light single of :data:`GENERIC`
    and a note saying why (not a library aircraft, or one without a mesh class).
    """
    from simulator.aircraft import load_aircraft
    from simulator.airframe import wingspan_m

    kind, span, area, length = GENERIC
    generic = build(kind, span, area, length)  # type: ignore[arg-type]
    if aircraft_key is None:
        return generic, None
    try:
        model = load_aircraft(aircraft_key)
    except ValueError as error:
        return (
            generic,
            f"aircraft {aircraft_key!r} drawn as a generic light single ({span:g} m span): {error}",
        )
    if model.key not in AIRCRAFT_CLASSES:
        return generic, f"aircraft {aircraft_key!r} has no mesh class; drawn as a generic light single"
    kind, length, high_wing = AIRCRAFT_CLASSES[model.key]
    return build(kind, wingspan_m(model), model.wing_area_m2, length, high_wing), None
