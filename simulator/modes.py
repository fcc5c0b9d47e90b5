"""Modes of a linear aircraft model: eigenvalues named as the textbooks name them, with their figures.

:func:`modes` names the eigenvalues of a :class:`~simulator.linearise.LinearModel` (full or decoupled):

* longitudinal: the fastest oscillatory pair is the **short period**, the slowest the **phugoid**, any
  other a **third oscillatory** mode; when the short period or the phugoid has split into two real
  roots they are named "short period (real)" / "phugoid (real)";
* lateral-directional: the oscillatory pair is the **Dutch roll**, the fastest real root the **roll
  subsidence**, the slowest the **spiral**; a second oscillatory pair (roll and spiral coupled) is the
  **roll-spiral (lateral phugoid)**;
* the model's own states (actuators, engine) and the kinematic ψ and h give their own modes
  ("elevator_position lag", "heading", "height", ...).

Each eigenvector is assigned to the channel (longitudinal, lateral, heading, height or an own state)
that carries most of it, with every component made comparable first: velocities divided by the trim
airspeed (→ rad), rates divided by |λ| (→ the angle they integrate to), height multiplied by |λ|/V
(→ flight-path angle), engine power divided by 100 %.

Figures of a mode (SI): eigenvalue λ, natural frequency ωn = |λ| (rad/s), damping ζ = −Re λ/|λ|, damped
period 2π/|Im λ| (s), time to half amplitude ln 2/(−Re λ) (s, stable) or to double ln 2/Re λ (unstable),
and the mode shape (eigenvector, normalised so the largest comparable component is 1 at phase 0).

:func:`approximations` gives the textbook approximations from the stability-axis A: short period from
the (α, q) block, phugoid from Lanchester (ωn = √(−g Zu/u0), ζ = −Xu/(2 ωn)), roll λ = Lp, Dutch roll
from the (β, r_s) block (Nelson, ch. 4 and 5), and the spiral from the quasi-static balance of roll
and yaw with gravity, λ = −(g cos θ0/u0)(Lβ Nr − Lr Nβ)/(Lβ Np − Lp Nβ) (McRuer, Ashkenas & Graham;
Cook, *Flight Dynamics Principles*; recalled), all with the primed (inertia-coupled) derivatives that
A holds. (Nelson's cruder spiral form (Lβ Nr − Lr Nβ)/Lβ is off by an order of magnitude on the Navion.)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import optimize

from simulator.linearise import LinearModel
from simulator.rigid_body import G0_MPS2

_REAL = 1e-9
"""|Im λ| (rad/s) below which an eigenvalue is real."""
_STILL = 1e-7
"""|λ| (1/s) below which a root is a pure integrator (heading), so its shape is not scaled by 1/|λ|."""


@dataclass(frozen=True)
class Mode:
    """One mode (an oscillatory pair counts once, with Im λ > 0)."""

    name: str
    eigenvalue: complex
    natural_frequency_radps: float
    damping_ratio: float
    period_s: float | None
    """Damped period 2π/ω_d (None for a real root)."""
    time_to_half_s: float | None
    """Time to half amplitude (None if unstable or neutral)."""
    time_to_double_s: float | None
    """Time to double amplitude (None if stable or neutral)."""
    shape: dict[str, complex]
    """State name → component of the eigenvector in comparable form (see the module docstring)."""

    @property
    def oscillatory(self) -> bool:
        return self.period_s is not None


def _figures(name: str, value: complex, shape: dict[str, complex]) -> Mode:
    wn = abs(value)
    zeta = -value.real / wn if wn > _STILL else 0.0  # a neutral root (heading) has no damping
    period = 2.0 * math.pi / abs(value.imag) if abs(value.imag) > _REAL else None
    half = math.log(2.0) / -value.real if value.real < -_STILL else None
    double = math.log(2.0) / value.real if value.real > _STILL else None
    return Mode(name, complex(value), wn, zeta, period, half, double, shape)


def _comparable(lin: LinearModel, vector: np.ndarray, value: complex) -> np.ndarray:
    tas = float(lin.y0[lin.outputs.index("V")])
    mag = max(abs(value), _STILL)
    factors = {"m/s": 1.0 / tas, "rad": 1.0, "rad/s": 1.0 / mag, "m": mag / tas, "%": 0.01}
    scaled = vector * np.array([factors[u] for u in lin.state_units])
    k = int(np.argmax(np.abs(scaled)))
    return scaled * (abs(scaled[k]) / scaled[k]) / abs(scaled[k])


def _channel(lin: LinearModel, shape: np.ndarray) -> str:
    weight: dict[str, float] = {}
    for name, channel, component in zip(lin.states, lin.state_channels, shape, strict=True):
        group = channel if name in _RIGID else name
        if name == "psi":
            group = "heading"
        elif name == "h":
            group = "height"
        weight[group] = weight.get(group, 0.0) + abs(component) ** 2
    return max(weight, key=weight.__getitem__)


_RIGID = {"u", "v", "w", "p", "q", "r", "V", "alpha", "beta", "p_s", "r_s", "phi", "theta"}


def _name_longitudinal(roots: list[complex]) -> list[str]:
    pairs = sorted((k for k, v in enumerate(roots) if abs(v.imag) > _REAL), key=lambda k: -abs(roots[k]))
    reals = sorted((k for k, v in enumerate(roots) if abs(v.imag) <= _REAL), key=lambda k: -abs(roots[k]))
    names = [""] * len(roots)
    if len(pairs) >= 2:
        names[pairs[0]], names[pairs[-1]] = "short period", "phugoid"
        for k in pairs[1:-1]:
            names[k] = "third oscillatory"
        for k in reals:
            names[k] = "height"  # with h in the set: the slow real root of the density gradient
    elif len(pairs) == 1:  # one pair: the short period or the phugoid split into reals
        fast = abs(roots[pairs[0]]) > max((abs(roots[k]) for k in reals), default=0.0)
        names[pairs[0]] = "short period" if fast else "phugoid"
        for k in reals:
            names[k] = "phugoid (real)" if fast else "short period (real)"
    else:
        for i, k in enumerate(reals):
            names[k] = "short period (real)" if i < 2 else "phugoid (real)"
    return names


def _name_lateral(roots: list[complex]) -> list[str]:
    pairs = sorted((k for k, v in enumerate(roots) if abs(v.imag) > _REAL), key=lambda k: -abs(roots[k]))
    reals = sorted((k for k, v in enumerate(roots) if abs(v.imag) <= _REAL), key=lambda k: -abs(roots[k]))
    names = [""] * len(roots)
    for i, k in enumerate(pairs):
        names[k] = "Dutch roll" if i == 0 else "roll-spiral (lateral phugoid)"
    if len(reals) >= 2:
        names[reals[0]], names[reals[-1]] = "roll subsidence", "spiral"
    for k in reals:
        names[k] = names[k] or ("roll subsidence" if len(pairs) < 2 else "lateral real")
    return names


def _decoupled(lin: LinearModel) -> np.ndarray:
    """``lin.a`` with the terms between the longitudinal set (and h) and the lateral set (and ψ) zeroed:
    the two sets' own dynamics, whose eigenvectors name the coupled model's modes."""
    lateral = np.array(
        [ch == "lat" or name == "psi" for name, ch in zip(lin.states, lin.state_channels, strict=True)]
    )
    a = lin.a.copy()
    a[np.ix_(lateral, ~lateral)] = 0.0
    a[np.ix_(~lateral, lateral)] = 0.0
    return a


def _channels(lin: LinearModel, values: np.ndarray, kept: list[int]) -> dict[int, str]:
    """The channel of each kept eigenvalue of ``lin.a``: that of the nearest eigenvalue of the decoupled
    sets (:func:`_decoupled`; one each, by least total distance), by its eigenvector. A weak coupling
    (a propeller's torque, which changes with the air's density, makes the height mode turn the aircraft
    a little, and over its time constant the heading dominates its eigenvector) moves the eigenvalues
    a little and leaves each mode its name."""
    own_values, own_vectors = np.linalg.eig(_decoupled(lin))
    rows, cols = optimize.linear_sum_assignment(np.abs(values[:, None] - own_values[None, :]))
    nearest = dict(zip(rows.tolist(), cols.tolist(), strict=True))
    return {
        k: _channel(lin, _comparable(lin, own_vectors[:, nearest[k]], own_values[nearest[k]])) for k in kept
    }


def modes(lin: LinearModel) -> list[Mode]:
    """The named modes of ``lin`` (full or decoupled), fastest first within each channel."""
    values, vectors = np.linalg.eig(lin.a)
    kept = [k for k in range(len(values)) if values[k].imag >= -_REAL]
    shapes = {k: _comparable(lin, vectors[:, k], values[k]) for k in kept}
    channels = _channels(lin, values, kept)
    names: dict[int, str] = {}
    for channel, namer in (("lon", _name_longitudinal), ("lat", _name_lateral)):
        ks = [k for k in kept if channels[k] == channel]
        for k, name in zip(ks, namer([complex(values[k]) for k in ks]), strict=True):
            names[k] = name
    for k in kept:
        if k not in names:
            names[k] = channels[k] if channels[k] in ("heading", "height") else f"{channels[k]} lag"
    result = [
        _figures(names[k], complex(values[k]), dict(zip(lin.states, shapes[k].tolist(), strict=True)))
        for k in kept
    ]
    order = {"lon": 0, "lat": 1}
    return sorted(result, key=lambda m: (order.get(_channel_of(m.name), 2), -m.natural_frequency_radps))


def _channel_of(name: str) -> str:
    if name.startswith(("short period", "phugoid", "third", "longitudinal")):
        return "lon"
    if name.startswith(("Dutch", "roll", "spiral", "lateral")):
        return "lat"
    return ""


def mode(modes_: list[Mode], name: str) -> Mode:
    """The mode called ``name`` in ``modes_``; ValueError naming the modes there otherwise."""
    for m in modes_:
        if m.name == name:
            return m
    raise ValueError(f"no {name!r} mode; the modes are {', '.join(m.name for m in modes_)}")


def approximations(lin: LinearModel) -> dict[str, Mode]:
    """Textbook approximations (see the module docstring) from a stability-axis linear model."""
    if lin.axes != "stability":
        raise ValueError("the mode approximations need the stability-axis linear model (axes='stability')")
    i = {name: k for k, name in enumerate(lin.states)}
    a = lin.a
    empty: dict[str, complex] = {}

    def block(rows: tuple[str, str]) -> complex:
        values = np.linalg.eigvals(a[np.ix_([i[r] for r in rows], [i[r] for r in rows])])
        return complex(max(values, key=lambda v: v.imag))

    zu_over_u0, xu = a[i["alpha"], i["V"]], a[i["V"], i["V"]]
    wn_ph = math.sqrt(max(-G0_MPS2 * zu_over_u0, 0.0))
    zeta_ph = -xu / (2.0 * wn_ph) if wn_ph > 0.0 else math.nan
    phugoid = complex(-zeta_ph * wn_ph, wn_ph * math.sqrt(max(1.0 - zeta_ph**2, 0.0)))
    l_beta, l_p, l_r = (a[i["p_s"], i[s]] for s in ("beta", "p_s", "r_s"))
    n_beta, n_p, n_r = (a[i["r_s"], i[s]] for s in ("beta", "p_s", "r_s"))
    g_over_u0 = G0_MPS2 * math.cos(float(lin.x0[i["theta"]])) / float(lin.x0[i["V"]])
    spiral = -g_over_u0 * (l_beta * n_r - l_r * n_beta) / (l_beta * n_p - l_p * n_beta)
    return {
        "short period": _figures("short period", block(("alpha", "q")), empty),
        "phugoid": _figures("phugoid", phugoid, empty),
        "roll subsidence": _figures("roll subsidence", complex(a[i["p_s"], i["p_s"]]), empty),
        "spiral": _figures("spiral", complex(spiral), empty),
        "Dutch roll": _figures("Dutch roll", block(("beta", "r_s")), empty),
    }
