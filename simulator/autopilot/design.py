"""Gains of our autopilot designed from the aircraft's own linearisation, and every loop's margins.

At each design point (a straight-and-level trim at 0.8, 1.0 and 1.25 times the aircraft file's trim
airspeed, at its trim altitude; points that do not trim are left out) the full linear model
(:func:`simulator.linearise.linearise`, stability axes, with the model's own actuator and engine
states) is closed loop by loop, inner loops first, each with those inside it closed:

=================  ==========================================  ============================================
loop               law (signs: see below)                      how its gain is chosen
=================  ==========================================  ============================================
pitch damper       δe += k_q q                                 root locus: short-period ζ = 0.75
pitch attitude     δe += k_θ (1 + ω_θ/s)(θ − θ_c)              crossover 0.4 ω_sp (closed damper), ω_θ = ωc/5
vertical speed     θ_c = k_vs (1 + ω_vs/s)(ḣ_c − ḣ) + ḣ_c/V     crossover ωc_θ/3, ω_vs = ωc/5
altitude           ḣ_c = k_h (h_c − h), limited to the v/s      crossover ωc_vs/3
                   select (acquire), then hold
auto-throttle      δt = k_v (1 + ω_v/s)(CAS_c − CAS)           crossover 0.25 rad/s, ω_v = ωc/4
roll damper        δa += k_p p                                 root locus: roll subsidence 1.3 × its own
roll attitude      δa += k_φ (1 + ω_φ/s)(φ − φ_c)              crossover min(0.3 λ_roll, 2) rad/s, ω_φ = ωc/5
heading            φ_c = k_ψ (ψ_c − ψ), |φ_c| ≤ bank limit     crossover ωc_φ/5
yaw damper         δr += k_r τs/(τs + 1) r, τ = 2 s            root locus: Dutch-roll ζ = 0.4
sideslip           δr −= k_β (1 + ω_β/s) β                     crossover 0.3 ω_dr, ω_β = ωc/5
course/localiser   ψ_c = χ_c − k_y (1 + ω_y/s) y               crossover ωc_ψ/4, ω_y = ωc/5
glide slope        ḣ_c = −V sin γ_gs − k_h (h − h_gs)          the altitude loop's gains
=================  ==========================================  ============================================

(signs: positive elevator is nose-down, positive aileron rolls left, positive rudder yaws left, so each
loop above is a negative-feedback loop; y is the lateral deviation, + right of the course line.)

A root-locus design sweeps the gain until the mode (tracked from its open-loop root) reaches its target,
then lowers it while the damper's own phase margin is under 60 deg or its gain margin under 8 dB (room
for the loops closed around it later; the F-16's pitch damper stops there at its slowest point, ζ 0.67). A
crossover design picks the gain that puts |L(jωc)| = 1 for the target ωc; if the loop's phase margin
there is under 50 deg or its gain margin under 8 dB, or a loop inside it falls under 47 deg or 7 dB,
ωc is lowered by 15 % and tried again, at most ten times: what the loop reaches is what is reported
(``DesignPoint.targets``), never forced.

Margins: each loop is broken at its own output (the contribution it adds to its surface or command),
with every other loop of a configuration closed: L(s) = −(what the loop would send)/(what is
injected). The gain margin is the smallest |20 log10 |L|| where the phase of L crosses −180 deg
(mod 360, up or down), the phase margin the smallest angular distance of ∠L from −180 deg where |L|
crosses 1 (a loop whose |L| stays under 1, a light damper, has no crossover: PM inf). A loop is checked
in every configuration it flies in (pitch/roll hold; altitude + heading + speed; vertical speed +
heading + speed; course; the approach on a 3 deg descent at the slowest point) and its worst figures
are reported. Each configuration's closed loop is checked stable (every eigenvalue's real part ≤ 1e-6
1/s: the kinematic integrators north/east are not in the model, ψ and y are neutral where no loop holds
them). Vertical speed held with the throttle fixed is not a configuration: at the slowest point the
speed then diverges slowly (Navion: a real root at +0.0024 1/s), so the vertical-speed modes are
checked with the auto-throttle.

The design is continuous; the law runs it discretely at the loop's step (Tustin), which adds about half
a step of delay: at the fastest crossover (5.3 rad/s, the F-16's pitch damper and the C172's pitch loop)
6 deg of phase at 50 Hz, 1.5 at 200 Hz, 0.3 at the sim's default 500 Hz.

The lateral deviation y is added to the linear model as ẏ = V (ψ + β) (the track angle's
perturbation, wings level); CAS as V times dCAS/dTAS at the design point.

The gains are scheduled over dynamic pressure (:class:`simulator.autopilot.elements.GainSchedule`).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy import signal

from simulator.aircraft import AircraftModel
from simulator.atmosphere import calibrated_airspeed_mps, isa
from simulator.autopilot.elements import GainSchedule
from simulator.linearise import LinearModel, linearise
from simulator.modes import mode, modes
from simulator.trim import FlightCondition, TrimError, TrimResult, trim

SPEED_FACTORS = (0.8, 1.0, 1.25)
"""Design points: these multiples of the aircraft file's trim TAS, at its trim altitude."""
GM_REQUIRED_DB = 6.0
PM_REQUIRED_DEG = 45.0
WASHOUT_TAU_S = 2.0
"""Yaw-damper washout time constant, s (passes the Dutch roll, lets a steady turn's yaw rate through)."""
APPROACH_GAMMA_RAD = math.radians(-3.0)

_PM_DESIGN_DEG = 50.0
_GM_DESIGN_DB = 8.0
_PM_DAMPER_DEG = 60.0
"""A damper's own PM at its design: room for the loops closed around it later."""
_PM_INNER_DEG = 47.0
_GM_INNER_DB = 7.0
_OMEGA = np.logspace(-3.0, 2.7, 300)
"""Frequency grid of the margin computations, rad/s."""

PLANT_OUTPUTS = ("cas", "alpha", "beta", "p", "q", "r", "phi", "theta", "psi", "h", "h_dot", "y")
"""Signals the loops measure (SI; cas m/s, y the lateral deviation m)."""
INPUTS = ("elevator", "aileron", "rudder", "throttle")

LOOPS = {
    "pitch_damper": "elevator_q",
    "pitch": "elevator_theta",
    "vertical_speed": "theta_cmd",
    "altitude": "h_dot_cmd",
    "autothrottle": "throttle_v",
    "roll_damper": "aileron_p",
    "roll": "aileron_phi",
    "heading": "phi_cmd",
    "yaw_damper": "rudder_r",
    "sideslip": "rudder_beta",
    "course": "psi_cmd",
    "glide_slope": "h_dot_cmd_gs",
    "localiser": "psi_cmd_loc",
}
"""Loop name -> the signal it produces (where it is broken for its margins)."""

CONFIGURATIONS = {
    "pitch and roll hold": ("pitch_damper", "pitch", "roll_damper", "roll", "yaw_damper"),
    "altitude, heading, speed": (
        "pitch_damper", "pitch", "vertical_speed", "altitude", "autothrottle",
        "roll_damper", "roll", "heading", "yaw_damper", "sideslip",
    ),
    "vertical speed, heading, speed": (
        "pitch_damper", "pitch", "vertical_speed", "autothrottle", "roll_damper", "roll", "heading",
        "yaw_damper",
    ),
    "course": (
        "pitch_damper", "pitch", "vertical_speed", "altitude", "autothrottle",
        "roll_damper", "roll", "heading", "course", "yaw_damper", "sideslip",
    ),
}  # fmt: skip
APPROACH = (
    "pitch_damper", "pitch", "vertical_speed", "glide_slope", "autothrottle",
    "roll_damper", "roll", "heading", "localiser", "yaw_damper", "sideslip",
)  # fmt: skip
"""The approach configuration, checked on a 3 deg descent at the slowest design point."""

GAIN_UNITS = {
    "k_q": "rad/(rad/s)", "k_theta": "rad/rad", "wi_theta": "rad/s", "k_vs": "rad/(m/s)", "k_ff": "rad/(m/s)",
    "wi_vs": "rad/s", "k_h": "(m/s)/m", "k_v": "1/(m/s)", "wi_v": "rad/s", "k_p": "rad/(rad/s)",
    "k_phi": "rad/rad", "wi_phi": "rad/s", "k_psi": "rad/rad", "k_r": "rad/(rad/s)",
    "k_beta": "rad/rad", "wi_beta": "rad/s", "k_y": "rad/m", "wi_y": "rad/s",
}  # fmt: skip
"""Every designed gain and its unit (k_*: gains, wi_*: PI integrator zeros, ki = k wi)."""


@dataclass(frozen=True)
class Block:
    """A linear loop: ``output = G(s) · Σ weight · signal`` (G as num/den in s, highest power first)."""

    output: str
    inputs: tuple[tuple[str, float], ...]
    num: tuple[float, ...]
    den: tuple[float, ...] = (1.0,)


def _pi(k: float, wi: float) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """k (1 + wi/s) = k (s + wi)/s."""
    return (k, k * wi), (1.0, 0.0)


def blocks(g: dict[str, float]) -> dict[str, Block]:
    """Every loop of the autopilot with gains ``g`` (names of :data:`GAIN_UNITS`), by loop name."""
    tau = WASHOUT_TAU_S
    return {
        "pitch_damper": Block("elevator_q", (("q", 1.0),), (g["k_q"],)),
        "pitch": Block(
            "elevator_theta",
            (("theta", 1.0), ("theta_cmd", -1.0), ("theta_ff", -1.0)),
            *_pi(g["k_theta"], g["wi_theta"]),
        ),
        "vertical_speed_ff": Block("theta_ff", (("h_dot_cmd", 1.0), ("h_dot_cmd_gs", 1.0)), (g["k_ff"],)),
        "vertical_speed": Block(
            "theta_cmd",
            (("h_dot_cmd", 1.0), ("h_dot_cmd_gs", 1.0), ("h_dot", -1.0)),
            *_pi(g["k_vs"], g["wi_vs"]),
        ),
        "altitude": Block("h_dot_cmd", (("h", -1.0),), (g["k_h"],)),
        "glide_slope": Block("h_dot_cmd_gs", (("h", -1.0),), (g["k_h"],)),
        "autothrottle": Block("throttle_v", (("cas", -1.0),), *_pi(g["k_v"], g["wi_v"])),
        "roll_damper": Block("aileron_p", (("p", 1.0),), (g["k_p"],)),
        "roll": Block("aileron_phi", (("phi", 1.0), ("phi_cmd", -1.0)), *_pi(g["k_phi"], g["wi_phi"])),
        "heading": Block("phi_cmd", (("psi", -1.0), ("psi_cmd", 1.0), ("psi_cmd_loc", 1.0)), (g["k_psi"],)),
        "yaw_damper": Block("rudder_r", (("r", 1.0),), (g["k_r"] * tau, 0.0), (tau, 1.0)),
        "sideslip": Block("rudder_beta", (("beta", -1.0),), *_pi(g["k_beta"], g["wi_beta"])),
        "course": Block("psi_cmd", (("y", -1.0),), *_pi(g["k_y"], g["wi_y"])),
        "localiser": Block("psi_cmd_loc", (("y", -1.0),), *_pi(g["k_y"], g["wi_y"])),
    }  # fmt: skip


def chosen(g: dict[str, float], names: Sequence[str]) -> dict[str, Block]:
    """The blocks of the loops ``names`` with gains ``g``; the vertical-speed loop brings its
    feedforward θ_ff = k_ff ḣ_c (k_ff = 1/V: the pitch change of a flight-path change at constant α)."""
    every = blocks(g)
    extra = ("vertical_speed_ff",) if "vertical_speed" in names else ()
    return {n: every[n] for n in (*names, *extra)}


_SURFACE = {
    "elevator_q": "elevator", "elevator_theta": "elevator", "throttle_v": "throttle",
    "aileron_p": "aileron", "aileron_phi": "aileron", "rudder_r": "rudder", "rudder_beta": "rudder",
}  # fmt: skip
"""The loops that drive a surface (or the throttle) directly: their signal -> the input they add to."""


@dataclass(frozen=True)
class Plant:
    """The aircraft's linear model with the loops' measurements as outputs (:data:`PLANT_OUTPUTS`)."""

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    d: np.ndarray
    states: tuple[str, ...]

    @classmethod
    def of(cls, model: AircraftModel, trim_result: TrimResult) -> Plant:
        """The plant at ``trim_result``: stability-axis linearisation + lateral deviation + CAS."""
        lin = linearise(model, trim_result, "stability")
        return cls.from_linear(lin, _cas_per_tas(trim_result))

    @classmethod
    def from_linear(cls, lin: LinearModel, cas_per_tas: float) -> Plant:
        """From a stability-axis :class:`LinearModel`; ``cas_per_tas`` is dCAS/dTAS at its trim."""
        n = lin.a.shape[0]
        v0 = float(lin.y0[lin.outputs.index("V")])
        a = np.zeros((n + 1, n + 1))
        a[:n, :n] = lin.a
        a[n, lin.states.index("psi")] = v0
        a[n, lin.states.index("beta")] = v0
        b = np.vstack([lin.b, np.zeros((1, lin.b.shape[1]))])
        rows_c, rows_d = [], []
        for name in PLANT_OUTPUTS:
            if name == "y":
                rows_c.append(np.eye(n + 1)[n])
                rows_d.append(np.zeros(lin.b.shape[1]))
                continue
            source, scale = ("V", cas_per_tas) if name == "cas" else (name, 1.0)
            i = lin.outputs.index(source)
            rows_c.append(scale * np.append(lin.c[i], 0.0))
            rows_d.append(scale * lin.d[i])
        return cls(a, b, np.array(rows_c), np.array(rows_d), (*lin.states, "y"))


def _cas_per_tas(trim_result: TrimResult) -> float:
    """dCAS/dTAS at the trim (central difference of the atmosphere's CAS)."""
    atm = isa(-trim_result.state[2])
    v = math.hypot(*trim_result.state[3:6])
    h = 1e-3 * v
    return (calibrated_airspeed_mps(v + h, atm) - calibrated_airspeed_mps(v - h, atm)) / (2.0 * h)


@dataclass(frozen=True)
class StateSpace:
    """ẋ = A x + B u, y = C x + D u (continuous; SISO when B, C, D are one column/row)."""

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    d: np.ndarray

    def response(self, omega_radps: np.ndarray) -> np.ndarray:
        """Frequency response of the SISO system at ``omega_radps`` (complex), by a linear solve at
        each frequency (exact for a defective A, e.g. the repeated integrators of ψ and y)."""
        n = self.a.shape[0]
        if n == 0:
            return np.full(omega_radps.shape, complex(self.d[0, 0]))
        pencil = 1j * omega_radps[:, None, None] * np.eye(n)[None] - self.a[None]
        x = np.linalg.solve(pencil, np.broadcast_to(self.b, (len(omega_radps), n, 1)))
        return self.d[0, 0] + (self.c[None] @ x)[:, 0, 0]


class ClosedLoop:
    """The plant with some loops closed: z = Cz x + Dz z (signals), ẋ = A0 x + B0 z."""

    def __init__(self, plant: Plant, loops: dict[str, Block]) -> None:
        self.signals = [*PLANT_OUTPUTS, *(b.output for b in loops.values())]
        index = {s: i for i, s in enumerate(self.signals)}
        parts = []
        for b in loops.values():
            a, bb, c, d = signal.tf2ss(b.num, b.den)
            parts.append((b, np.atleast_2d(a), np.atleast_2d(bb), np.atleast_2d(c), np.atleast_2d(d)))
        n_p = plant.a.shape[0]
        n = n_p + sum(p[1].shape[0] for p in parts)
        nz = len(self.signals)
        ny = len(PLANT_OUTPUTS)
        s_u = np.zeros((len(INPUTS), nz))  # plant inputs as sums of loop outputs
        for b in loops.values():
            if b.output in _SURFACE:
                s_u[INPUTS.index(_SURFACE[b.output]), index[b.output]] = 1.0
        self.a0 = np.zeros((n, n))
        self.b0 = np.zeros((n, nz))
        self.cz = np.zeros((nz, n))
        self.dz = np.zeros((nz, nz))
        self.a0[:n_p, :n_p] = plant.a
        self.b0[:n_p] = plant.b @ s_u
        self.cz[:ny, :n_p] = plant.c
        self.dz[:ny] = plant.d @ s_u
        k = n_p
        for b, a, bb, c, d in parts:
            w = np.zeros(nz)
            for name, weight in b.inputs:
                if name in index:
                    w[index[name]] = weight
            m = a.shape[0]
            row = index[b.output]
            self.a0[k : k + m, k : k + m] = a
            self.b0[k : k + m] = bb @ w[None, :]
            self.cz[row, k : k + m] = c[0]
            self.dz[row] = d[0, 0] * w
            k += m

    def eigenvalues(self) -> np.ndarray:
        """Closed-loop eigenvalues, 1/s."""
        m = np.linalg.solve(np.eye(len(self.signals)) - self.dz, self.cz)
        return np.linalg.eigvals(self.a0 + self.b0 @ m)

    def broken_at(self, output: str) -> StateSpace:
        """The loop gain L(s) = −(signal ``output`` as the loops would make it)/(signal injected)."""
        k = self.signals.index(output)
        cz, dz = self.cz.copy(), self.dz.copy()
        cz[k] = 0.0
        dz[k] = 0.0
        e = np.zeros((len(self.signals), 1))
        e[k, 0] = 1.0
        m = np.linalg.inv(np.eye(len(self.signals)) - dz)
        a = self.a0 + self.b0 @ m @ cz
        b = self.b0 @ m @ e
        c = self.cz[[k]] + self.dz[[k]] @ m @ cz
        d = self.dz[[k]] @ m @ e
        return StateSpace(a, -b, c, -d)


@dataclass(frozen=True)
class Margins:
    """A loop's figures: crossover (rad/s; NaN if |L| never crosses 1), gain margin (dB; inf if the
    phase never crosses −180 deg), phase margin (deg; inf without a crossover)."""

    crossover_radps: float
    gain_margin_db: float
    phase_margin_deg: float

    @property
    def ok(self) -> bool:
        """Meets GM ≥ 6 dB and PM ≥ 45 deg."""
        return self.gain_margin_db >= GM_REQUIRED_DB and self.phase_margin_deg >= PM_REQUIRED_DEG


def margins(loop: StateSpace, omega_radps: np.ndarray = _OMEGA) -> Margins:
    """Gain and phase margins of the loop gain ``loop`` (module docstring), from its frequency response
    on ``omega_radps`` with the crossings interpolated in log frequency."""
    h = loop.response(omega_radps)
    mag_db = 20.0 * np.log10(np.maximum(np.abs(h), 1e-300))
    phase = np.degrees(np.unwrap(np.angle(h)))
    log_w = np.log10(omega_radps)
    crossovers, pms = [], []
    for i in np.nonzero(np.sign(mag_db[:-1]) != np.sign(mag_db[1:]))[0]:
        f = mag_db[i] / (mag_db[i] - mag_db[i + 1])
        crossovers.append(10.0 ** (log_w[i] + f * (log_w[i + 1] - log_w[i])))
        p = phase[i] + f * (phase[i + 1] - phase[i])
        pms.append(180.0 - abs((p + 180.0) % 360.0 - 180.0))
    gms = []
    shifted = (phase + 180.0) / 360.0  # integer where the phase is −180 (mod 360)
    for i in np.nonzero(np.floor(shifted[:-1]) != np.floor(shifted[1:]))[0]:
        target = 360.0 * max(math.floor(shifted[i]), math.floor(shifted[i + 1])) - 180.0
        f = (target - phase[i]) / (phase[i + 1] - phase[i])
        gms.append(abs(mag_db[i] + f * (mag_db[i + 1] - mag_db[i])))
    if not crossovers:
        return Margins(math.nan, min(gms, default=math.inf), math.inf)
    worst = int(np.argmin(pms))
    return Margins(float(crossovers[worst]), float(min(gms, default=math.inf)), float(pms[worst]))


@dataclass(frozen=True)
class LoopReport:
    """One loop's worst margins over the configurations it flies in."""

    name: str
    margins: Margins
    configuration: str
    """The configuration (and design point) of the worst figures."""


@dataclass(frozen=True)
class DesignPoint:
    """Gains designed at one trim, and the figures the design aimed at."""

    tas_mps: float
    altitude_m: float
    qbar_pa: float
    cas_mps: float
    gains: dict[str, float]
    targets: dict[str, float]
    """What the design reached (the targets are in the module docstring): the dampers' mode damping
    ratios and roll-mode root (1/s), every other loop's crossover (rad/s)."""
    trim: TrimResult = field(repr=False)


@dataclass(frozen=True)
class Design:
    """The autopilot's gains for one aircraft: design points, the schedule, and every loop's margins."""

    aircraft: str
    points: tuple[DesignPoint, ...]
    loops: tuple[LoopReport, ...]
    stable: bool
    """Every configuration's closed loop is stable at every design point."""

    def schedule(self) -> GainSchedule:
        """The gains over dynamic pressure (Pa)."""
        return gain_schedule(self.points)

    @property
    def ok(self) -> bool:
        """Every loop meets its margins and every closed loop is stable."""
        return self.stable and all(loop.margins.ok for loop in self.loops)


def gain_schedule(points: Sequence[DesignPoint]) -> GainSchedule:
    """Every gain of ``points`` (by increasing q̄) scheduled over dynamic pressure, Pa."""
    names = list(points[0].gains)
    return GainSchedule(
        "qbar_pa", [p.qbar_pa for p in points], {n: [p.gains[n] for p in points] for n in names}
    )


def _mode_root(poles: np.ndarray, near: complex) -> complex:
    return complex(poles[int(np.argmin(np.abs(poles - near)))])


def _damping(root: complex) -> float:
    return -root.real / abs(root) if abs(root) > 0.0 else 1.0


def _design_ok(plant: Plant, loops: dict[str, Block], new: str, pm_new_deg: float = _PM_DESIGN_DEG) -> bool:
    """The new loop has PM ≥ ``pm_new_deg`` and GM ≥ 8 dB, the loops inside it keep PM ≥ 47 deg and
    GM ≥ 7 dB."""
    closed = ClosedLoop(plant, loops)
    for name in (n for n in loops if n in LOOPS):
        m = margins(closed.broken_at(LOOPS[name]))
        pm, gm = (pm_new_deg, _GM_DESIGN_DB) if name == new else (_PM_INNER_DEG, _GM_INNER_DB)
        if m.phase_margin_deg < pm or m.gain_margin_db < gm:
            return False
    return True


def design_point(model: AircraftModel, trim_result: TrimResult) -> DesignPoint:
    """Design every loop at one trim (module docstring), inner loops first."""
    plant = Plant.of(model, trim_result)
    lin = linearise(model, trim_result, "stability")
    v0 = math.hypot(*trim_result.state[3:6])
    g: dict[str, float] = dict.fromkeys(GAIN_UNITS, 0.0)
    g["k_ff"] = 1.0 / v0
    targets: dict[str, float] = {}

    def loops(*names: str) -> dict[str, Block]:
        return chosen(g, names)

    def root_locus(loop: str, gain: str, start: complex, reached, k_max: float, *inner: str) -> complex:
        """Set ``gain`` to the smallest value on a log sweep (1e-3 .. k_max) at which the mode starting
        at ``start`` (tracked from root to root) satisfies ``reached(root)`` (k_max if none does), then
        lower it (bisection over the sweep) to the largest at which the loop's margins hold
        (:func:`_design_ok`); returns the mode's root there."""
        sweep = np.logspace(-3.0, math.log10(k_max), 100)
        roots = []
        for k in sweep:
            g[gain] = float(k)
            roots.append(
                _mode_root(
                    ClosedLoop(plant, loops(*inner, loop)).eigenvalues(), roots[-1] if roots else start
                )
            )
            if reached(roots[-1]):
                break
        good, bad = -1, len(roots) - 1
        g[gain] = float(sweep[bad])
        if _design_ok(plant, loops(*inner, loop), loop, _PM_DAMPER_DEG):
            return roots[bad]
        while bad - good > 1:
            mid = (good + bad) // 2
            g[gain] = float(sweep[mid])
            ok = _design_ok(plant, loops(*inner, loop), loop, _PM_DAMPER_DEG)
            good, bad = (mid, bad) if ok else (good, mid)
        g[gain] = float(sweep[good]) if good >= 0 else 0.0
        return roots[good] if good >= 0 else start

    lon_modes, lat_modes = modes(lin.longitudinal()), modes(lin.lateral())
    sp = mode(lon_modes, "short period").eigenvalue
    sp_closed = root_locus("pitch_damper", "k_q", sp, lambda r: _damping(r) >= 0.75, 2.0)
    targets["short_period_damping"] = _damping(sp_closed)
    dutch = mode(lat_modes, "Dutch roll").eigenvalue
    targets["dutch_roll_damping"] = _damping(
        root_locus("yaw_damper", "k_r", dutch, lambda r: _damping(r) >= 0.4, 5.0)
    )
    roll = mode(lat_modes, "roll subsidence").eigenvalue
    roll_closed = root_locus(
        "roll_damper", "k_p", roll, lambda r: r.real <= 1.3 * roll.real, 2.0, "yaw_damper"
    )
    targets["roll_subsidence_radps"] = -float(roll_closed.real)

    def crossover(loop: str, gain: str, zero: str | None, ratio: float, omega_c: float, *inner: str) -> float:
        """Design ``loop``'s gain for crossover ``omega_c`` (its PI zero at ωc/ratio) with ``inner``
        closed, lowering ωc by 15 % (at most ten times) until the margins of :func:`_design_ok` hold."""
        for _ in range(11):
            if zero is not None:
                g[zero] = omega_c / ratio
            g[gain] = 1.0
            unit = ClosedLoop(plant, loops(*inner, loop)).broken_at(LOOPS[loop])
            g[gain] = float(1.0 / abs(unit.response(np.array([omega_c]))[0]))
            if _design_ok(plant, loops(*inner, loop), loop):
                break
            omega_c *= 0.85
        targets[f"{loop}_crossover_radps"] = omega_c
        return omega_c

    wc_theta = crossover("pitch", "k_theta", "wi_theta", 5.0, 0.4 * abs(sp_closed), "pitch_damper")
    wc_vs = crossover("vertical_speed", "k_vs", "wi_vs", 5.0, wc_theta / 3.0, "pitch_damper", "pitch")
    crossover("altitude", "k_h", None, 1.0, wc_vs / 3.0, "pitch_damper", "pitch", "vertical_speed")
    lon = ("pitch_damper", "pitch", "vertical_speed", "altitude")
    crossover("autothrottle", "k_v", "wi_v", 4.0, 0.25, *lon)
    wc_phi = crossover(
        "roll", "k_phi", "wi_phi", 5.0, min(0.3 * abs(roll_closed), 2.0), "roll_damper", "yaw_damper"
    )
    lat = ("roll_damper", "roll", "yaw_damper")
    wc_psi = crossover("heading", "k_psi", None, 1.0, wc_phi / 5.0, *lat)
    crossover("sideslip", "k_beta", "wi_beta", 5.0, 0.3 * abs(dutch), *lat, "heading")
    crossover("course", "k_y", "wi_y", 5.0, wc_psi / 4.0, *lat, "heading", "sideslip", *lon)
    atm = isa(-trim_result.state[2])
    return DesignPoint(
        tas_mps=v0,
        altitude_m=-trim_result.state[2],
        qbar_pa=0.5 * atm.density_kgm3 * v0 * v0,
        cas_mps=calibrated_airspeed_mps(v0, atm),
        gains=g,
        targets=targets,
        trim=trim_result,
    )


STALL_SPEED_RESOLUTION_MPS = 0.05
"""How close :func:`stall_speed_mps` brackets the slowest level trim, m/s."""


@functools.lru_cache(maxsize=32)
def stall_speed_mps(
    model: AircraftModel, altitude_m: float | None = None, tas_mps: float | None = None
) -> float:
    """Vs1, the 1 g stall speed with the configuration as the file gives it (flaps and gear as they are):
    the slowest straight-and-level trim's TAS at ``altitude_m`` (default: the file's trim altitude), m/s,
    bracketed to :data:`STALL_SPEED_RESOLUTION_MPS` by bisection between 1 m/s and ``tas_mps``, a speed
    that trims there (default: the file's trim TAS).
    Below it the trim runs out of angle of attack (α beyond ``alpha_stall_rad``) or of elevator (the
    F-16's minimum speed is its pitch authority's). C172 at 1000 m: 23.9 m/s TAS, 22.8 m/s CAS (44 kt;
    the POH gives 48 KCAS flaps up at 2400 lb); Navion 28.8 m/s TAS, 27.4 m/s CAS (53 kt).

    Raises TrimError if ``tas_mps`` does not trim level there."""
    h = model.trim_altitude_m if altitude_m is None else float(altitude_m)
    slow, fast = 1.0, model.trim_tas_mps if tas_mps is None else float(tas_mps)
    trim(model, FlightCondition(h, fast))  # the bracket's upper end must trim
    while fast - slow > STALL_SPEED_RESOLUTION_MPS:
        middle = 0.5 * (slow + fast)
        try:
            trim(model, FlightCondition(h, middle))
        except TrimError:
            slow = middle
        else:
            fast = middle
    return fast


def design_points(
    model: AircraftModel, altitude_m: float | None = None, tas_mps: float | None = None
) -> list[TrimResult]:
    """The trims to design at: :data:`SPEED_FACTORS` times ``tas_mps`` (default: the file's trim TAS)
    at ``altitude_m`` (default: the file's trim altitude); those that cannot be trimmed are left out."""
    h = model.trim_altitude_m if altitude_m is None else altitude_m
    v = model.trim_tas_mps if tas_mps is None else tas_mps
    trims = []
    for factor in SPEED_FACTORS:
        try:
            trims.append(trim(model, FlightCondition(h, factor * v)))
        except TrimError:
            continue
    if not trims:
        raise TrimError(f"{model.key}: no design point trims around {v:g} m/s at {h:g} m")
    return trims


def check(points: Sequence[DesignPoint], model: AircraftModel) -> tuple[list[LoopReport], bool]:
    """Every loop's worst margins over every configuration and point, and whether all closed loops are
    stable (module docstring)."""
    worst: dict[str, LoopReport] = {}
    stable = True
    cases = [(p, p.trim, name, config) for p in points for name, config in CONFIGURATIONS.items()]
    slow = min(points, key=lambda p: p.tas_mps)
    try:
        descent = trim(model, FlightCondition(slow.altitude_m, slow.tas_mps, gamma_rad=APPROACH_GAMMA_RAD))
        cases.append((slow, descent, "approach", APPROACH))
    except TrimError:
        pass
    for point, trim_result, name, config in cases:
        plant = Plant.of(model, trim_result)
        closed = ClosedLoop(plant, chosen(point.gains, config))
        if np.max(closed.eigenvalues().real) > 1e-6:
            stable = False
        where = f"{name} at {point.tas_mps:.1f} m/s"
        for loop in config:
            m = margins(closed.broken_at(LOOPS[loop]))
            old = worst.get(loop)
            if old is None or _score(m) < _score(old.margins):
                worst[loop] = LoopReport(loop, m, where)
    return [worst[n] for n in LOOPS if n in worst], stable


def _score(m: Margins) -> float:
    """How close a loop is to failing its margins (smaller: worse), for picking its worst case."""
    return min(m.gain_margin_db / GM_REQUIRED_DB, m.phase_margin_deg / PM_REQUIRED_DEG)


@functools.lru_cache(maxsize=16)
def _gains_cached(
    model: AircraftModel, altitude_m: float | None, tas_mps: float | None
) -> tuple[DesignPoint, ...]:
    points = (design_point(model, t) for t in design_points(model, altitude_m, tas_mps))
    return tuple(sorted(points, key=lambda p: p.qbar_pa))


def design_gains(
    model: AircraftModel, altitude_m: float | None = None, tas_mps: float | None = None
) -> tuple[DesignPoint, ...]:
    """The design points (gains at each, by increasing q̄) around ``tas_mps`` at ``altitude_m``
    (defaults: the aircraft file's trim). Cached per model and condition: designing takes seconds."""
    h = model.trim_altitude_m if altitude_m is None else float(altitude_m)
    v = model.trim_tas_mps if tas_mps is None else float(tas_mps)
    return _gains_cached(model, h, v)


def design(model: AircraftModel, altitude_m: float | None = None, tas_mps: float | None = None) -> Design:
    """Design the autopilot for ``model`` over its design points and check every loop's margins
    (cached like :func:`design_gains`)."""
    h = model.trim_altitude_m if altitude_m is None else float(altitude_m)
    v = model.trim_tas_mps if tas_mps is None else float(tas_mps)
    return _design_cached(model, h, v)


@functools.lru_cache(maxsize=16)
def _design_cached(model: AircraftModel, altitude_m: float, tas_mps: float) -> Design:
    points = design_gains(model, altitude_m, tas_mps)
    reports, stable = check(points, model)
    return Design(model.key, points, tuple(reports), stable)


__all__ = [
    "CONFIGURATIONS",
    "GAIN_UNITS",
    "LOOPS",
    "Block",
    "ClosedLoop",
    "Design",
    "DesignPoint",
    "LoopReport",
    "Margins",
    "Plant",
    "StateSpace",
    "blocks",
    "design",
    "design_gains",
    "design_point",
    "design_points",
    "gain_schedule",
    "margins",
    "stall_speed_mps",
]
