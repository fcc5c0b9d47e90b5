"""Engine models: the jet's power-state lag (Stevens & Lewis) and a piston engine with a fixed-pitch
propeller (:class:`FixedPitchPropeller`).

**Jet power state** (Stevens & Lewis, *Aircraft Control and Simulation*, 2nd ed., §3.6, the F-16
engine model): the engine's power level P (percent, 0–100; 50 = military, 100 = maximum
afterburner) follows the commanded power Pc through a first-order lag whose rate depends on the gap
and on crossing the afterburner boundary::

    Pc ≥ 50, P ≥ 50:  Ṗ = 5 (Pc − P)
    Pc ≥ 50, P < 50:  Ṗ = r(60 − P) (60 − P)      (light the burner: aim at 60 until P = 50)
    Pc < 50, P ≥ 50:  Ṗ = 5 (40 − P)              (drop out of burner: aim at 40)
    Pc < 50, P < 50:  Ṗ = r(Pc − P) (Pc − P)
    r(d) = 1.0 for d ≤ 25, 0.1 for d ≥ 50, 1.9 − 0.036 d between (1/s)

The thrust itself comes from the engine's tables at P (for the F-16: ``F16_prop.dml``).
"""

from __future__ import annotations

import bisect
import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass

from simulator.atmosphere import RHO0_KGPM3
from simulator.codegen import compile_function, indented


def _rtau(dp: float) -> float:
    if dp <= 25.0:
        return 1.0
    if dp >= 50.0:
        return 0.1
    return 1.9 - 0.036 * dp


def power_rate(power_pct: float, command_pct: float) -> float:
    """Ṗ, percent/s, of the Stevens & Lewis power state at ``power_pct`` commanded to ``command_pct``."""
    if command_pct >= 50.0:
        if power_pct >= 50.0:
            return 5.0 * (command_pct - power_pct)
        gap = 60.0 - power_pct
        return _rtau(gap) * gap
    if power_pct >= 50.0:
        return 5.0 * (40.0 - power_pct)
    gap = command_pct - power_pct
    return _rtau(gap) * gap


GAGG_FERRAR_OFFSET = 0.117
"""Gagg–Ferrar: shaft power at full throttle ∝ (σ − 0.117)/0.883, σ = ρ/ρ0 (unsupercharged piston)."""


def gagg_ferrar_lapse_source(density_ratio: str) -> str:
    """Full-throttle shaft power of an unsupercharged piston engine relative to sea level as a source
    expression of ``density_ratio`` (an expression of σ = ρ/ρ0; ``GAGG_FERRAR_OFFSET`` bound)."""
    return f"((({density_ratio}) - GAGG_FERRAR_OFFSET) / (1.0 - GAGG_FERRAR_OFFSET))"


gagg_ferrar_lapse: Callable[[float], float] = compile_function(
    "gagg_ferrar_lapse",
    ["def gagg_ferrar_lapse(density_ratio):", f"    return {gagg_ferrar_lapse_source('density_ratio')}"],
    {"GAGG_FERRAR_OFFSET": GAGG_FERRAR_OFFSET},
)
gagg_ferrar_lapse.__doc__ = """gagg_ferrar_lapse(density_ratio)

Full-throttle shaft power of an unsupercharged piston engine relative to sea level, at σ = ρ/ρ0
(:func:`gagg_ferrar_lapse_source`)."""


@dataclass(frozen=True)
class FixedPitchPropeller:
    """A piston engine driving a fixed-pitch propeller (SI; rpm as revolutions per second, rps).

    **Engine**: at throttle δt (0..1) and shaft speed n the engine delivers
    ``P = δt · rated_power_w · lapse(σ) · n / rated_rps`` (constant torque at a given throttle, the
    usual first model of a piston engine, with the Gagg–Ferrar lapse :func:`gagg_ferrar_lapse`).

    **Propeller**: thrust ``T = CT(J) ρ n² D⁴`` and absorbed power ``P = CP(J) ρ n³ D⁵``, with the
    advance ratio ``J = V/(n D)`` (V the airspeed along the shaft) and CT, CP tabulated against J,
    linear between the points and held beyond the last.

    **Speed from throttle**: the shaft turns where the engine's power equals the propeller's. With
    ``n = V/(J D)`` this is ``CP(J)/J² = δt k / (ρ V² D³)``, k = rated_power_w · lapse / rated_rps;
    the left side falls with J up to the propeller's windmilling point (the table's smallest CP/J²,
    ``J_max``), so J is found by a search over the table and one quadratic in the segment (exact for
    the piecewise-linear CP, no iteration). Beyond J_max (too little power for the airspeed) the
    propeller is held at J_max. At V = 0 the static balance ``δt k = CP(0) ρ n² D⁵`` gives n.
    """

    diameter_m: float
    rated_power_w: float
    rated_rps: float
    advance_ratio_nd: tuple[float, ...]
    thrust_coefficient_nd: tuple[float, ...]
    power_coefficient_nd: tuple[float, ...]
    thrust_offset_z_m: float = 0.0
    """Thrust line below the CG (body z, m): a nose-up moment z·T."""
    thrust_offset_y_m: float = 0.0
    """Thrust line right of the CG (body y, m): a nose-left moment −y·T (the C172's loaded CG is 1.34 in
    left of its propeller's axis)."""
    sense: float = 1.0
    """+1: the propeller turns clockwise seen from behind (its rotation vector along +x, JSBSim's
    default sense and most American engines'), −1 anticlockwise. The shaft's torque on the airframe is
    −sense·P/ω about x, P/ω the engine's torque (JSBSim's ``FGPropeller``, ``−Sense·EnginePower/ω``):
    with the engine's constant torque at a throttle, ``δt·k/(2π)``, k as in the class docstring. A
    clockwise propeller rolls the aircraft left."""
    p_factor_m_per_rad: float = 0.0
    """P-factor, as JSBSim's ``p_factor`` (there in inches): the thrust acts off the shaft, shifted across
    the disc by ``sense · p_factor · ε · (w, −v)/√(v² + w²)`` in body (y, z), where ε = atan2(√(v² + w²),
    u + v_i) is the angle of the air through the disc to the shaft (v_i the induced velocity of
    momentum theory, as in :attr:`tail_in_slipstream`) and u, v, w the airspeed in body axes. A
    clockwise propeller at positive α yaws the aircraft left."""
    polar_inertia_kgm2: float = 0.0
    """The propeller's (and the engine's turning parts') inertia about the shaft, kg·m² (JSBSim's
    ``ixx``): its angular momentum H = sense·I·2πn along x makes the gyroscopic moment −ω × H on the
    airframe, ω the body's rate: pitching the nose down yaws a clockwise propeller's aircraft left (the
    tail-wheel take-off's swing), yawing right pitches it down. JSBSim adds +ω × H for propeller files
    without a version above 1 (its c172p's prop_75in2f among them) and −ω × H for later ones."""
    tail_in_slipstream: bool = False
    """The elevator's and rudder's moments (Cmδe, Cnδr) act at the slipstream's dynamic pressure, not
    the free stream's (JSBSim's c172p, its ``qbar-induced-psf``): momentum theory's far wake,
    q̄_s = |½ρ·u|u| + T/A| with A the disc's area and u the airspeed along the shaft (JSBSim's
    ``FGPropeller`` induced velocity, (u + 2 v_i)² = u|u| + 2T/(ρA)); 1.31 q̄ at the C172's 40 m/s level
    trim at 1000 m, 1.64 at 30 m/s."""

    @property
    def disc_area_m2(self) -> float:
        """The propeller disc's area, m²."""
        return math.pi * self.diameter_m**2 / 4.0

    def slipstream_dynamic_pressure_pa(
        self, density_kgm3: float, v_axial_mps: float, thrust_n: float
    ) -> float:
        """The far wake's dynamic pressure (Pa) at air density (kg/m³), airspeed along the shaft (m/s)
        and thrust (N): |½ρ·u|u| + T/A| (see :attr:`tail_in_slipstream`)."""
        return abs(0.5 * density_kgm3 * v_axial_mps * abs(v_axial_mps) + thrust_n / self.disc_area_m2)

    def __post_init__(self) -> None:
        j, ct, cp = self.advance_ratio_nd, self.thrust_coefficient_nd, self.power_coefficient_nd
        for name in ("diameter_m", "rated_power_w", "rated_rps"):
            value = getattr(self, name)
            if not (value > 0.0 and math.isfinite(value)):
                raise ValueError(f"propeller {name} must be positive and finite, got {value!r}")
        if self.sense not in (1.0, -1.0):
            raise ValueError(
                f"propeller sense must be +1 (clockwise seen from behind) or -1, got {self.sense!r}"
            )
        if not (self.polar_inertia_kgm2 >= 0.0 and math.isfinite(self.polar_inertia_kgm2)):
            raise ValueError(
                f"propeller polar_inertia_kgm2 must be ≥ 0 and finite, got {self.polar_inertia_kgm2!r}"
            )
        if not (self.p_factor_m_per_rad >= 0.0 and math.isfinite(self.p_factor_m_per_rad)):
            raise ValueError(
                f"propeller p_factor_m_per_rad must be ≥ 0 and finite, got {self.p_factor_m_per_rad!r}"
            )
        if not (len(j) == len(ct) == len(cp) >= 2):
            raise ValueError(
                f"propeller tables need the same number (≥ 2) of J, CT and CP points, "
                f"got {len(j)}, {len(ct)}, {len(cp)}"
            )
        if j[0] != 0.0 or any(b <= a for a, b in itertools.pairwise(j)):
            raise ValueError(f"propeller advance ratios must start at 0 and increase, got {j!r}")
        if any(not (c > 0.0 and math.isfinite(c)) for c in cp):
            raise ValueError(f"propeller power coefficients must be positive, got {cp!r}")
        lines, namespace = self.operating_point_source("op_", "throttle", "rho", "v")
        compiled = compile_function(
            "operating_point",
            ["def operating_point(throttle, rho, v):", *indented(lines), "    return op_n, op_thrust"],
            namespace,
        )
        object.__setattr__(self, "_operating_point", compiled)

    @property
    def windmill_advance_ratio_nd(self) -> float:
        """J_max: the largest advance ratio the engine can hold (see the class docstring)."""
        return self.advance_ratio_nd[len(_descending_power_ratios(self))]

    def operating_point(
        self, throttle: float, density_kgm3: float, v_axial_mps: float
    ) -> tuple[float, float]:
        """(shaft speed n rps, thrust N) at throttle 0..1, air density (kg/m³) and airspeed along the
        shaft (m/s; negative is taken as 0): :meth:`operating_point_source` compiled."""
        return self._operating_point(throttle, density_kgm3, v_axial_mps)  # type: ignore[attr-defined]

    def operating_point_source(
        self, prefix: str, throttle: str, density: str, v_axial: str
    ) -> tuple[list[str], dict[str, object]]:
        """The operating point as source lines and their globals (every name starting with ``prefix``):
        from the locals named ``throttle`` (0..1), ``density`` (kg/m³) and ``v_axial`` (m/s) the shaft
        speed ``<prefix>n`` (rps) and thrust ``<prefix>thrust`` (N), see the class docstring. The one
        copy behind :meth:`operating_point` and the derivative model's generated rates."""
        p = prefix
        j, ct, cp = self.advance_ratio_nd, self.thrust_coefficient_nd, self.power_coefficient_nd
        g = _descending_power_ratios(self)
        # CP = a + b J in each segment, and CT's rises and the segments' widths (for the interpolation)
        cp_slope = tuple((cp[i + 1] - cp[i]) / (j[i + 1] - j[i]) for i in range(len(j) - 1))
        cp_offset = tuple(cp[i] - cp_slope[i] * j[i] for i in range(len(j) - 1))
        lines = [
            f"if {throttle} <= 0.0:",
            f"    {p}k = 0.0",
            "else:",
            f"    {p}k = {throttle} * {p}rated_w * {gagg_ferrar_lapse_source(f'{density} / RHO0_KGPM3')}"
            f" / {p}rated_rps",
            f"if {p}k <= 0.0:",
            f"    {p}n = {p}thrust = 0.0",
            "else:",
            f"    {p}v = {v_axial} if {v_axial} > 0.0 else 0.0",
            f"    if {p}v < 1e-6:",
            f"        {p}n = math.sqrt({p}k * {p}k_d5 / ({p}cp0 * {density}))",
            f"        {p}thrust = {p}ct0 * {density} * {p}n * {p}n * {p}d4",
            "    else:",
            f"        {p}target = {p}k / ({density} * {p}v * {p}v * {p}d3)",
            "        # segment i: J[i]..J[i+1] with g(J[i]) ≥ target > g(J[i+1]); g(J[0] = 0) is infinite",
            f"        {p}i = {len(g)} - bisect_left({p}g_ascending, {p}target)",
            f"        if {p}i >= {len(g)}:",
            f"            {p}jr = {p}j_max",
            "        else:",
            f"            {p}a, {p}b = {p}cp_offset[{p}i], {p}cp_slope[{p}i]",
            f"            {p}jr = ({p}b + math.sqrt({p}b * {p}b + 4.0 * {p}target * {p}a))"
            f" / (2.0 * {p}target)",
            f"        {p}n = {p}v / ({p}jr * {p}d)",
            "        # CT(jr), linear between the table's points and held beyond its ends",
            f"        if {p}jr <= {p}j[0]:",
            f"            {p}ct_j = {p}ct[0]",
            "        else:",
            f"            {p}m = bisect_right({p}j, {p}jr)",
            f"            if {p}m >= {len(j)}:",
            f"                {p}ct_j = {p}ct[-1]",
            "            else:",
            f"                {p}ct_j = {p}ct[{p}m - 1]"
            f" + {p}ct_rise[{p}m] * ({p}jr - {p}j[{p}m - 1]) / {p}j_width[{p}m]",
            f"        {p}thrust = {p}ct_j * {density} * {p}n * {p}n * {p}d4",
        ]
        namespace = {
            "math": math,
            "bisect_left": bisect.bisect_left,
            "bisect_right": bisect.bisect_right,
            "RHO0_KGPM3": RHO0_KGPM3,
            "GAGG_FERRAR_OFFSET": GAGG_FERRAR_OFFSET,
            f"{p}rated_w": self.rated_power_w,
            f"{p}rated_rps": self.rated_rps,
            f"{p}d": self.diameter_m,
            f"{p}d3": self.diameter_m**3,
            f"{p}d4": self.diameter_m**4,
            f"{p}k_d5": 1.0 / self.diameter_m**5,
            f"{p}cp0": cp[0],
            f"{p}ct0": ct[0],
            f"{p}g_ascending": g[::-1],
            f"{p}j_max": j[len(g)],
            f"{p}cp_offset": cp_offset,
            f"{p}cp_slope": cp_slope,
            f"{p}j": j,
            f"{p}ct": ct,
            f"{p}ct_rise": (0.0, *(ct[i] - ct[i - 1] for i in range(1, len(j)))),
            f"{p}j_width": (0.0, *(j[i] - j[i - 1] for i in range(1, len(j)))),
        }
        return lines, namespace

    def moments_source(
        self, prefix: str, density: str, u: str, v: str, w: str
    ) -> tuple[list[str], dict[str, object]]:
        """The propeller's moments about the CG (body axes, N·m) as source lines and their globals, to
        follow :meth:`operating_point_source`'s lines of the same ``prefix`` (they use its ``<prefix>k``
        and ``<prefix>thrust``): ``<prefix>mx``, the shaft's torque (:attr:`sense`), and ``<prefix>my``,
        ``<prefix>mz``, the thrust's off the CG (:attr:`thrust_offset_z_m`, :attr:`thrust_offset_y_m`)
        and its P-factor shift (:attr:`p_factor_m_per_rad`), from the locals named ``density``
        (kg/m³) and ``u``, ``v``, ``w`` (airspeed in body axes, m/s); and ``<prefix>spin``, the
        propeller's angular momentum along x (N·m·s, :attr:`polar_inertia_kgm2`), whose gyroscopic
        moment the rigid body's rates add (it needs the body's rate, not the air-relative one)."""
        p = prefix
        lines = [
            f"{p}mx = {p}torque_per_k * {p}k",
            f"{p}offset_y, {p}offset_z = {p}offset_y0, {p}offset_z0",
        ]
        if self.p_factor_m_per_rad:
            lines += [
                f"{p}across = math.sqrt({v} * {v} + {w} * {w})",
                f"if {p}across > 1e-4:",
                f"    {p}wake2 = {u} * abs({u}) + 2.0 * {p}thrust / ({density} * {p}area)",
                f"    {p}wake = math.sqrt({p}wake2) if {p}wake2 > 0.0 else -math.sqrt(-{p}wake2)",
                f"    {p}through = 0.5 * ({u} + {p}wake)  # u + v_i",
                f"    {p}shift = {p}pf * math.atan2({p}across, {p}through) / {p}across",
                f"    {p}offset_y = {p}offset_y + {p}shift * {w}",
                f"    {p}offset_z = {p}offset_z - {p}shift * {v}",
            ]
        lines += [
            f"{p}my = {p}offset_z * {p}thrust",
            f"{p}mz = -{p}offset_y * {p}thrust",
            f"{p}spin = {p}spin_per_n * {p}n",
        ]
        namespace = {
            "math": math,
            f"{p}torque_per_k": -self.sense / (2.0 * math.pi),
            f"{p}offset_y0": self.thrust_offset_y_m,
            f"{p}offset_z0": self.thrust_offset_z_m,
            f"{p}pf": self.sense * self.p_factor_m_per_rad,
            f"{p}area": self.disc_area_m2,
            f"{p}spin_per_n": self.sense * self.polar_inertia_kgm2 * 2.0 * math.pi,
        }
        return lines, namespace


def _descending_power_ratios(propeller: FixedPitchPropeller) -> tuple[float, ...]:
    """CP/J² at the table's points from J[1] up to the windmilling point, where it stops falling."""
    j, cp = propeller.advance_ratio_nd, propeller.power_coefficient_nd
    g = [cp[i] / (j[i] * j[i]) for i in range(1, len(j))]
    last = next((i for i in range(1, len(g)) if g[i] >= g[i - 1]), len(g))
    return tuple(g[:last])
