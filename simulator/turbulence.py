"""Continuous turbulence per MIL-F-8785C / MIL-HDBK-1797: Dryden and von Kármán, seeded and repeatable.

**Spectra** (one-sided, per rad/s of temporal frequency ω, for an aircraft at airspeed V through
frozen turbulence; σ intensities, L scale lengths, b wingspan; MIL-F-8785C §3.7.2)::

    Dryden      Φu = σu² 2Lu/(πV) / (1 + (Lu ω/V)²)
                Φv = σv² Lv/(πV) (1 + 3 (Lv ω/V)²) / (1 + (Lv ω/V)²)²        (Φw likewise with Lw)
    von Kármán  Φu = σu² 2Lu/(πV) / (1 + (1.339 Lu ω/V)²)^(5/6)
                Φv = σv² Lv/(πV) (1 + 8/3 (1.339 Lv ω/V)²) / (1 + (1.339 Lv ω/V)²)^(11/6)
    both        Φp = σw² 0.8/V (π/(4b))^(1/3) / Lw^(2/3) / (1 + (4bω/(πV))²)
                Φq = (ω/V)² / (1 + (4bω/(πV))²) Φw,     Φr = (ω/V)² / (1 + (3bω/(πV))²) Φv

**Filters.** Each component is white noise through a rational filter whose squared gain is the
spectrum: exactly for Dryden; for von Kármán, the rational approximations published with
MIL-HDBK-1797 (as used by the MathWorks Aerospace Blockset "Von Karman Wind Turbulence Model"),
written here with MIL-F-8785C's scale lengths::

    Hu = σu √(2Lu/(πV)) (1 + 0.25 T s) / (1 + 1.357 T s + 0.1987 T² s²),                    T = Lu/V
    Hv = σv √(Lv/(πV)) (1 + 2.7478 T s + 0.3398 T² s²) / (1 + 2.9958 T s + 1.9754 T² s² + 0.1539 T³ s³)

(T = Lv/V; Hw likewise with Lw). The rate filters are Hp = σw √(0.8/V) (π/(4b))^(1/6) / (Lw^(1/3)
(1 + 4b/(πV) s)), q = −(s/V)/(1 + 4b/(πV) s) · w and r = +(s/V)/(1 + 3b/(πV) s) · v (driven by the
same noise as w and v). The continuous filters are discretised exactly for white-noise input
(zero-order-hold state transition and the Van Loan integral of the noise covariance), so the sampled
series has the continuous process's covariance at the sample instants; only aliasing near the Nyquist
frequency differs from the spectra above. The generator also gives u's rate along the path through r's
filter, r_u = +(s/V)/(1 + 3b/(πV) s) · u, filtering the sampled u (the lag's zero-order-hold
equivalent; it starts at 0 and builds up over the lag, 0.3 s on the C172 at 33 m/s): near the ground,
where u and v lie along and across the mean wind, the yaw gust is the path derivative of whatever
part of them lies along the body's y (:func:`gust_to_body`).

**Axes and signs.** The generator's u, v, w are gust velocities of the air (m/s) in the
specification's axes: body axes above 2000 ft; below 1000 ft u along the mean wind, v horizontal to
its right, w down; in between, :func:`gust_to_body` blends the two linearly in height, as the MathWorks
blocks do [secondary]. :func:`gust_to_body` turns them into the body axes the airframe takes (calm air:
u along the aircraft's horizontal heading). p, q, r are the air's angular velocity (rad/s, body axes):
p = ∂w/∂y, q = −∂w/∂x, r = ∂v/∂x, so the aerodynamic velocity and rates are the body's minus the
gust's. (MIL-F-8785C writes its q and r gust terms as +∂w/∂x and −∂v/∂x; the spectra are the same.)

**Intensities and scales** (altitude h above ground, converted from the specification's feet):

* h ≤ 1000 ft: Lw = h, Lu = Lv = h / (0.177 + 0.000823 h)^1.2 ft; σw = 0.1 W20,
  σu = σv = σw / (0.177 + 0.000823 h)^0.4; W20 (wind speed at 20 ft) = 15 / 30 / 45 kt for light /
  moderate / severe. h is held at 10 ft or more.
* h ≥ 2000 ft: Lu = Lv = Lw = 1750 ft (Dryden) or 2500 ft (von Kármán); σu = σv = σw from the
  probability-of-exceedance table below at 1e-2 / 1e-3 / 1e-5 for light / moderate / severe,
  linear in altitude between its rows, zero above its last non-zero entry.
* in between: each σ and L linear in h between its values at 1000 ft and 2000 ft.

The table is MIL-F-8785C Figure 7 ("high-altitude turbulence intensities") as tabulated in the
MathWorks Aerospace Blockset documentation of its Dryden and von Kármán blocks [secondary: recalled
from that documentation, not re-read in the specification; the light/moderate/severe mapping to
1e-2/1e-3/1e-5 is the same documentation's].

The generator (:class:`Turbulence`) has an immutable configuration and a small mutable state; it is
stepped at the loop rate with the current height and airspeed. The filters are re-derived only when
the height or airspeed has moved by more than ``reschedule_tolerance`` (relative) since the last
derivation; between those, a step is three small matrix-vector products on preallocated arrays.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Final, Literal, NamedTuple

import numpy as np
import scipy.linalg

from simulator.rigid_body import rotate_ned_to_body

Model = Literal["dryden", "von_karman"]
Severity = Literal["light", "moderate", "severe"]

FT_M: Final = 0.3048
KT_MPS: Final = 1852.0 / 3600.0
W20_MPS: Final = {"light": 15.0 * KT_MPS, "moderate": 30.0 * KT_MPS, "severe": 45.0 * KT_MPS}
"""Wind speed at 20 ft for each severity (MIL-F-8785C), m/s."""
EXCEEDANCE: Final = {"light": 1e-2, "moderate": 1e-3, "severe": 1e-5}
"""Probability of exceedance of the high-altitude intensity used for each severity."""
POE_ALTITUDES_FT: Final = (500, 1750, 3750, 7500, 15000, 25000, 35000, 45000, 55000, 65000, 75000, 80000)
POE_SIGMA_FTPS: Final = {
    1e-2: (6.6, 6.9, 7.4, 6.7, 4.6, 2.7, 0.4, 0.0, 0.0, 0.0, 0.0, 0.0),
    1e-3: (8.6, 9.6, 10.6, 10.1, 8.0, 6.6, 5.0, 4.2, 2.7, 0.0, 0.0, 0.0),
    1e-5: (15.6, 17.6, 23.0, 23.6, 22.1, 20.0, 16.0, 15.1, 12.1, 7.9, 6.2, 5.1),
}
"""High-altitude RMS intensity (ft/s) against altitude (ft) per probability of exceedance."""
HIGH_ALTITUDE_SCALE_FT: Final = {"dryden": 1750.0, "von_karman": 2500.0}
MIN_HEIGHT_FT: Final = 10.0
MIN_AIRSPEED_MPS: Final = 5.0
"""Airspeeds below this are treated as this, m/s: the frozen-turbulence model needs V > 0 and means
nothing at a walking pace (the field then passes at this speed, a light wind's). At 1 m/s a C172 stopped
on the runway in a 10 kt headwind with light turbulence (its airspeed 1–2 m/s, the gust's share of it
rescheduling the filters every few ticks) had its gust filters blow up, 143 m/s in a tick; at 5 m/s the
same run stays within a few m/s (our run: the flapped c172-landing, seed 11, 200 Hz)."""
_NOISE_INTENSITY: Final = math.pi
"""Two-sided PSD (per Hz) of the driving noise that makes the one-sided output PSD per rad/s |H|²."""
_NOISE_BLOCK: Final = 512


class Scales(NamedTuple):
    """Turbulence intensities (m/s) and scale lengths (m) at one height."""

    sigma_u_mps: float
    sigma_v_mps: float
    sigma_w_mps: float
    length_u_m: float
    length_v_m: float
    length_w_m: float


class Gust(NamedTuple):
    """Gust velocities of the air (m/s; the generator's in the specification's axes, see the module
    docstring, :func:`gust_to_body` in body axes) and the air's angular velocity (rad/s, body axes)."""

    u_mps: float
    v_mps: float
    w_mps: float
    p_radps: float
    q_radps: float
    r_radps: float
    r_u_radps: float = 0.0
    """The generator's only (0 in body axes): u's rate along the flight path through the yaw gust's
    filter, (s/V)/(1 + 3b/(πV) s)·u, for the yaw gust of mean-wind axes turned off the path
    (:func:`gust_to_body`)."""


LOW_ALTITUDE_FT: Final = 1000.0
"""At and below this height the turbulence velocities are in mean-wind axes (MIL-F-8785C)."""
HIGH_ALTITUDE_FT: Final = 2000.0
"""At and above this height they are in body axes."""
CALM_WIND_MPS: Final = 0.1
"""Below this mean wind speed, the mean-wind axes take the aircraft's heading for the wind's direction."""


def gust_to_body(
    gust: Gust,
    h_agl_m: float,
    q_body_to_ned: tuple[float, float, float, float],
    wind_ned_mps: tuple[float, float, float],
) -> Gust:
    """The generator's gust with its velocities in body axes (m/s), at height above ground ``h_agl_m``
    (m), for the aircraft's attitude (unit quaternion body→NED, scalar first) and the mean wind (NED,
    m/s). Below 1000 ft the gust's (u, v, w) are along (mean wind, horizontal right of it, down) and are
    rotated into the body; above 2000 ft they are body axes already; in between, linear in height.
    p and q are body axes at every height (w's derivatives across the span and along the path, whatever
    way u points); the yaw gust r = ∂v/∂x is the path derivative of the lateral gust in body axes: below
    1000 ft, of the part of u and v along the body's y (a·r_u + c·r, a and c the cosines of the wind's
    axes with body y; in a headwind r turns with v, −r). The result's ``r_u_radps`` is 0."""
    blend = (h_agl_m / FT_M - LOW_ALTITUDE_FT) / (HIGH_ALTITUDE_FT - LOW_ALTITUDE_FT)
    if blend >= 1.0:
        return gust._replace(r_u_radps=0.0)
    wn, we = wind_ned_mps[0], wind_ned_mps[1]
    speed = math.hypot(wn, we)
    if speed < CALM_WIND_MPS:  # no mean wind: its axes along the aircraft's heading
        qw, qx, qy, qz = q_body_to_ned
        wn, we = 1.0 - 2.0 * (qy * qy + qz * qz), 2.0 * (qx * qy + qw * qz)  # body x in NED, horizontal
        speed = math.hypot(wn, we)
        if speed < 1e-9:  # nose straight up or down: any horizontal direction will do
            wn, we, speed = 1.0, 0.0, 1.0
    cn, ce = wn / speed, we / speed
    u, v, w = gust.u_mps, gust.v_mps, gust.w_mps
    low = rotate_ned_to_body(q_body_to_ned, (u * cn - v * ce, u * ce + v * cn, w))
    qw, qx, qy, qz = q_body_to_ned
    y_north, y_east = 2.0 * (qx * qy - qw * qz), 1.0 - 2.0 * (qx * qx + qz * qz)  # body y in NED
    r_low = (y_north * cn + y_east * ce) * gust.r_u_radps + (y_east * cn - y_north * ce) * gust.r_radps
    b = max(blend, 0.0)
    return Gust(
        (1.0 - b) * low[0] + b * u, (1.0 - b) * low[1] + b * v, (1.0 - b) * low[2] + b * w,
        gust.p_radps, gust.q_radps, (1.0 - b) * r_low + b * gust.r_radps,
    )  # fmt: skip


def _low_altitude(h_ft: float, severity: Severity) -> Scales:
    k = 0.177 + 0.000823 * h_ft
    sigma_w = 0.1 * W20_MPS[severity]
    sigma_uv = sigma_w / k**0.4
    length_uv = h_ft / k**1.2 * FT_M
    return Scales(sigma_uv, sigma_uv, sigma_w, length_uv, length_uv, h_ft * FT_M)


def _high_altitude(h_ft: float, model: Model, severity: Severity) -> Scales:
    sigma = float(np.interp(h_ft, POE_ALTITUDES_FT, POE_SIGMA_FTPS[EXCEEDANCE[severity]])) * FT_M
    length = HIGH_ALTITUDE_SCALE_FT[model] * FT_M
    return Scales(sigma, sigma, sigma, length, length, length)


def scales(h_m: float, model: Model, severity: Severity) -> Scales:
    """Intensities and scale lengths of MIL-F-8785C at height ``h_m`` above ground (see the module)."""
    h_ft = max(h_m / FT_M, MIN_HEIGHT_FT)
    if h_ft <= LOW_ALTITUDE_FT:
        return _low_altitude(h_ft, severity)
    if h_ft >= HIGH_ALTITUDE_FT:
        return _high_altitude(h_ft, model, severity)
    low, high = _low_altitude(LOW_ALTITUDE_FT, severity), _high_altitude(HIGH_ALTITUDE_FT, model, severity)
    f = (h_ft - LOW_ALTITUDE_FT) / (HIGH_ALTITUDE_FT - LOW_ALTITUDE_FT)
    return Scales(*(a + f * (b - a) for a, b in zip(low, high, strict=True)))


def spectrum(
    model: Model, component: str, omega_radps: np.ndarray, s: Scales, airspeed_mps: float, wingspan_m: float
) -> np.ndarray:
    """The specification's one-sided PSD of a component ('u', 'v', 'w', 'p', 'q', 'r') per rad/s
    ((m/s)²/(rad/s) or (rad/s)²/(rad/s)) at temporal frequencies ``omega_radps`` (exact von Kármán
    forms, not the filters' approximations)."""
    v, b = airspeed_mps, wingspan_m
    w = np.asarray(omega_radps, dtype=float)

    def translational(sigma: float, length: float, longitudinal: bool) -> np.ndarray:
        x = length * w / v
        if model == "dryden":
            if longitudinal:
                return sigma**2 * 2.0 * length / (math.pi * v) / (1.0 + x**2)
            return sigma**2 * length / (math.pi * v) * (1.0 + 3.0 * x**2) / (1.0 + x**2) ** 2
        y = (1.339 * x) ** 2
        if longitudinal:
            return sigma**2 * 2.0 * length / (math.pi * v) / (1.0 + y) ** (5.0 / 6.0)
        return sigma**2 * length / (math.pi * v) * (1.0 + 8.0 / 3.0 * y) / (1.0 + y) ** (11.0 / 6.0)

    if component == "u":
        return translational(s.sigma_u_mps, s.length_u_m, True)
    if component == "v":
        return translational(s.sigma_v_mps, s.length_v_m, False)
    if component == "w":
        return translational(s.sigma_w_mps, s.length_w_m, False)
    if component == "p":
        return (
            s.sigma_w_mps**2 * 0.8 / v * (math.pi / (4.0 * b)) ** (1.0 / 3.0) / s.length_w_m ** (2.0 / 3.0)
        ) / (1.0 + (4.0 * b * w / (math.pi * v)) ** 2)
    if component == "q":
        return (w / v) ** 2 / (1.0 + (4.0 * b * w / (math.pi * v)) ** 2) * spectrum(model, "w", w, s, v, b)
    if component == "r":
        return (w / v) ** 2 / (1.0 + (3.0 * b * w / (math.pi * v)) ** 2) * spectrum(model, "v", w, s, v, b)
    raise ValueError(f"turbulence component must be one of u, v, w, p, q, r, got {component!r}")


# --------------------------------------------------------------------------------------------------
# Filters
# --------------------------------------------------------------------------------------------------


def rate_gust_lags_s(wingspan_m: float, airspeed_mps: float) -> tuple[float, float]:
    """The rate gusts' lags (s): 4b/(πV) of p's and q's filters, 3b/(πV) of r's (and r_u's)."""
    return 4.0 * wingspan_m / (math.pi * airspeed_mps), 3.0 * wingspan_m / (math.pi * airspeed_mps)


def _tf_to_ss(num_ascending: tuple[float, ...], den_ascending: tuple[float, ...]):
    """Controllable canonical (A, B, C) of a strictly proper filter; coefficients of s⁰, s¹, ..."""
    den = np.array(den_ascending[::-1], dtype=float)
    num = np.array(num_ascending[::-1], dtype=float) / den[0]
    den = den / den[0]
    n = len(den) - 1
    a = np.zeros((n, n))
    a[0, :] = -den[1:]
    a[1:, :-1] = np.eye(n - 1)
    b = np.zeros((n, 1))
    b[0, 0] = 1.0
    c = np.zeros((1, n))
    c[0, n - len(num) :] = num
    return a, b, c


def _with_rate(a, b, c, lag_s: float, gain: float):
    """Append the lag state ξ (ξ̇ = (y − ξ)/τ) that makes gain (y − ξ)/τ = gain s/(1 + τ s) · y."""
    n = a.shape[0]
    a2 = np.zeros((n + 1, n + 1))
    a2[:n, :n] = a
    a2[n, :n] = c[0] / lag_s
    a2[n, n] = -1.0 / lag_s
    b2 = np.vstack([b, [[0.0]]])
    c2 = np.zeros((2, n + 1))
    c2[0, :n] = c[0]
    c2[1, :n] = gain * c[0] / lag_s
    c2[1, n] = -gain / lag_s
    return a2, b2, c2


def _chains(model: Model, s: Scales, v: float, b: float):
    """(A, B, C, output rows) of the four noise-driven chains: u; v and r; w and q; p."""
    tu, tv, tw = s.length_u_m / v, s.length_v_m / v, s.length_w_m / v
    ku = s.sigma_u_mps * math.sqrt(2.0 * s.length_u_m / (math.pi * v))
    kv = s.sigma_v_mps * math.sqrt(s.length_v_m / (math.pi * v))
    kw = s.sigma_w_mps * math.sqrt(s.length_w_m / (math.pi * v))
    if model == "dryden":
        u = _tf_to_ss((ku,), (1.0, tu))
        lateral = [
            _tf_to_ss((k, k * math.sqrt(3.0) * t), (1.0, 2.0 * t, t * t)) for k, t in ((kv, tv), (kw, tw))
        ]
    else:
        u = _tf_to_ss((ku, ku * 0.25 * tu), (1.0, 1.357 * tu, 0.1987 * tu * tu))
        lateral = [
            _tf_to_ss(
                (k, k * 2.7478 * t, k * 0.3398 * t * t), (1.0, 2.9958 * t, 1.9754 * t * t, 0.1539 * t**3)
            )
            for k, t in ((kv, tv), (kw, tw))
        ]
    kp = (
        s.sigma_w_mps
        * math.sqrt(0.8 / v)
        * (math.pi / (4.0 * b)) ** (1.0 / 6.0)
        / s.length_w_m ** (1.0 / 3.0)
    )
    tp, tr = rate_gust_lags_s(b, v)
    return (
        (*u, (0,)),
        (*_with_rate(*lateral[0], tr, 1.0 / v), (1, 5)),
        (*_with_rate(*lateral[1], tp, -1.0 / v), (2, 4)),
        (*_tf_to_ss((kp,), (1.0, tp)), (3,)),
    )


def _expm(m: np.ndarray) -> np.ndarray:
    """Matrix exponential by scaling and squaring of an order-18 Taylor series (error < 1e-15 relative
    after scaling to norm ≤ 0.5). The matrices here are ≤ 10 × 10 with ‖M dt‖ well below 1, where
    this is some 50 times cheaper than scipy's Padé ``expm``, which matters when a climbing aircraft
    re-derives the filters every few steps."""
    norm = float(np.abs(m).sum(axis=1).max())
    squarings = max(0, math.ceil(math.log2(norm / 0.5))) if norm > 0.5 else 0
    a = m / 2.0**squarings
    result = np.eye(m.shape[0]) + a
    term = a
    for k in range(2, 19):
        term = term @ a / k
        result += term
    for _ in range(squarings):
        result = result @ result
    return result


def _discretise(a: np.ndarray, b: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(Ad, Ld): transition and a square root of the noise covariance (Ld Ldᵀ = Qd, Van Loan's
    method) of ẋ = A x + B ε sampled every ``dt``, with ε white of intensity π."""
    n = a.shape[0]
    m = np.zeros((2 * n, 2 * n))
    m[:n, :n] = -a
    m[:n, n:] = _NOISE_INTENSITY * (b @ b.T)
    m[n:, n:] = a.T
    e = _expm(m * dt)
    ad = e[n:, n:].T
    return ad, _sqrt_psd(ad @ e[:n, n:])


def _stationary_covariance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Stationary state covariance P of ẋ = A x + B ε (A P + P Aᵀ + π B Bᵀ = 0)."""
    return scipy.linalg.solve_continuous_lyapunov(a, -_NOISE_INTENSITY * (b @ b.T))


def _sqrt_psd(m: np.ndarray) -> np.ndarray:
    """Lower-triangular L with L Lᵀ = M for a symmetric positive semi-definite M: Cholesky with
    non-positive pivots (rounding, in the nearly singular covariances of short steps) set to zero.
    Plain loops: for these ≤ 5 × 5 matrices LAPACK's call overhead is the larger cost."""
    n = m.shape[0]
    a = m.tolist()
    low = [[0.0] * n for _ in range(n)]
    for j in range(n):
        pivot = a[j][j] - sum(low[j][k] * low[j][k] for k in range(j))
        if pivot <= 0.0:
            continue
        d = math.sqrt(pivot)
        low[j][j] = d
        for i in range(j + 1, n):
            low[i][j] = (a[i][j] - sum(low[i][k] * low[j][k] for k in range(j))) / d
    return np.array(low)


@dataclass(frozen=True)
class TurbulenceConfig:
    """What turbulence to generate: ``model`` 'dryden' or 'von_karman', ``severity`` 'light',
    'moderate' or 'severe', the aircraft's ``wingspan_m`` (m, for the rate terms), the step
    ``dt_s`` (s), and the relative change of height or airspeed that re-derives the filters."""

    wingspan_m: float
    dt_s: float
    model: Model = "dryden"
    severity: Severity = "moderate"
    reschedule_tolerance: float = 0.05

    def __post_init__(self) -> None:
        if self.model not in HIGH_ALTITUDE_SCALE_FT:
            raise ValueError(f"turbulence model must be 'dryden' or 'von_karman', got {self.model!r}")
        if self.severity not in W20_MPS:
            raise ValueError(
                f"turbulence severity must be 'light', 'moderate' or 'severe', got {self.severity!r}"
            )
        for name in ("wingspan_m", "dt_s", "reschedule_tolerance"):
            value = getattr(self, name)
            if not (value > 0.0 and math.isfinite(value)):
                raise ValueError(f"turbulence {name} must be positive and finite, got {value!r}")


class Turbulence:
    """A seeded turbulence generator: ``reset(seed)``, then ``step(h_agl_m, airspeed_mps)`` once per
    loop tick of ``config.dt_s``. The same seed and inputs give the same gusts, bit for bit.

    The first step after a reset starts the filters from a draw of their stationary distribution, so
    the gusts are statistically stationary from the first sample. A filter state that is no longer
    finite starts again so, at once (``restarts`` counts them): the gust stays a number.
    """

    def __init__(self, config: TurbulenceConfig, seed: int) -> None:
        self.config = config
        n = 8 if config.model == "dryden" else 11
        self._x = np.zeros(n)
        self._tmp = np.zeros(n)
        self._ad = np.zeros((n, n))
        self._ld = np.zeros((n, n))
        self._c = np.zeros((6, n))
        self._xi_u = math.nan  # u through the yaw filter's lag (NaN: start it at the next u)
        self._lag_r_s = self._pole_r = math.nan
        self.reset(seed)

    def reset(self, seed: int) -> None:
        """Restart the noise from ``seed``; the next step draws a fresh stationary state."""
        self._rng = np.random.Generator(np.random.PCG64(seed))
        self._noise = np.empty((_NOISE_BLOCK, self._x.size))
        self._k = _NOISE_BLOCK
        self._h_m = math.nan  # NaN: the next step derives the filters and draws a stationary state
        self._v_mps = math.nan
        self._started = False
        self.restarts = 0

    def _schedule(self, h_m: float, v: float) -> None:
        cfg = self.config
        s = scales(h_m, cfg.model, cfg.severity)
        self._ad[:] = 0.0
        self._ld[:] = 0.0
        self._c[:] = 0.0
        i = 0
        for a, b, c, rows in _chains(cfg.model, s, v, cfg.wingspan_m):
            n = a.shape[0]
            self._ad[i : i + n, i : i + n], self._ld[i : i + n, i : i + n] = _discretise(a, b, cfg.dt_s)
            if not self._started:  # start from a draw of the stationary distribution
                self._x[i : i + n] = _sqrt_psd(_stationary_covariance(a, b)) @ self._rng.standard_normal(n)
            for row, out in zip(rows, c, strict=True):
                self._c[row, i : i + n] = out
            i += n
        if not self._started:
            self._xi_u = math.nan
        self._lag_r_s = rate_gust_lags_s(cfg.wingspan_m, v)[1]
        self._pole_r = math.exp(-cfg.dt_s / self._lag_r_s)
        self._started = True
        self._h_m, self._v_mps = h_m, v

    def step(self, h_agl_m: float, airspeed_mps: float) -> Gust:
        """The gust at this tick for height above ground ``h_agl_m`` (m) and airspeed (m/s), then
        advance the filters by one ``dt_s``. Raises ValueError for a non-finite input."""
        if not (math.isfinite(h_agl_m) and math.isfinite(airspeed_mps)):
            raise ValueError(
                f"turbulence needs a finite height and airspeed, got {h_agl_m!r} m, {airspeed_mps!r} m/s"
            )
        v = max(airspeed_mps, MIN_AIRSPEED_MPS)
        tol = self.config.reschedule_tolerance
        if not (
            abs(v - self._v_mps) <= tol * self._v_mps and abs(h_agl_m - self._h_m) <= tol * abs(self._h_m)
        ):
            self._schedule(h_agl_m, v)
        if self._k == _NOISE_BLOCK:
            self._rng.standard_normal(out=self._noise)
            self._k = 0
        values = (self._c @ self._x).tolist()
        if not all(map(math.isfinite, values)):  # a filter that blew up starts again, stationary
            self._started = False
            self._schedule(h_agl_m, v)
            self.restarts += 1
            values = (self._c @ self._x).tolist()
        u = values[0]
        if math.isnan(self._xi_u):  # r_u starts at 0 and builds up over the lag
            self._xi_u = u
        r_u = (u - self._xi_u) / (self._lag_r_s * self._v_mps)  # (s/V)/(1 + τ s)·u, τ = 3b/(πV)
        self._xi_u = self._pole_r * self._xi_u + (1.0 - self._pole_r) * u  # the lag, u held over the step
        gust = Gust(*values, r_u)
        np.matmul(self._ad, self._x, out=self._tmp)
        self._tmp += self._ld @ self._noise[self._k]
        self._x, self._tmp = self._tmp, self._x
        self._k += 1
        return gust
