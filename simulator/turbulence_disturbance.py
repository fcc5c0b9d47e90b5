"""The run's continuous turbulence as the disturbance a synthetic pilot designs against: its effect on the
task's attitude about the trim, carried back to the stick as an equivalent disturbance at the element
input, as lines (:class:`pilot_models.forcing.Lines`) a pilot model weighs as it weighs a sum of sines.

The airframe's step linearised about the trim (:class:`simulator.synthetic_pilot.AircraftMotion`: A, the
stick's B, the body gust's G, the angle's row c) gives at each angular frequency ω (z = e^{jω dt}) the
angle's response to the stick, Hc = c (zI − A)⁻¹ B, and to each body-axis gust component. The
turbulence's four independent chains (MIL-F-8785C, :mod:`simulator.turbulence`: u with the r_u it
makes; v with the r it makes; w with the q it makes; p) in the specification's axes, turned into body
axes at the trim attitude as the sim turns them (:func:`simulator.turbulence.gust_to_body`, mean-wind
axes near the ground), each give a response h_i(ω) per unit of the chain's gust velocity; its one-sided
PSD S_i(ω) is the
specification's at the trim's height and airspeed (:func:`simulator.turbulence.spectrum`, the exact
forms the generator's filters approximate). The equivalent stick disturbance has the PSD
S_d(ω) = Σ_i |h_i(ω)/Hc(ω)|² S_i(ω), so that through the element it moves the attitude as the
turbulence does, pilot or no pilot; sampled at ``LINES_RAD_S`` on geometric bins of width Δω_k, each
line's amplitude is √(2 S_d(ω_k) Δω_k) (a sine of amplitude a has variance a²/2).

Assumptions (ours): the aircraft stays near its trim (height, airspeed, attitude: the spectra and the
axes are the trim's); the chains are independent of each other, as the generator makes them.

Checked against the sim's own turbulence (``tests/simulator/test_turbulence_disturbance.py``, moderate,
Dryden, 1000 m): through a crossover-model pilot's loop it predicts the Navion's bank RMS at 1.34°
against 1.39-1.49° flown (seeds 3-5, 60 and 120 s), its roll rate at 5.06°/s against 5.29-5.87, and
the C172's pitch at 0.75° against 0.69-0.72°. The lines stop at 50 rad/s: taking them to 300 rad/s
moves the Navion's predicted roll rate by 0.02 %.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from pilot_models.forcing import Lines
from simulator.turbulence import Gust, TurbulenceConfig, gust_to_body, rate_gust_lags_s, scales, spectrum

if TYPE_CHECKING:
    from simulator.synthetic_pilot import AircraftMotion

LINES_RAD_S = np.geomspace(0.05, 50.0, 121)
"""Angular frequencies (rad/s) of the equivalent disturbance's lines: 20 a decade, past both ends of a
pilot's band (the pilot models' loops cross over at 1-6 rad/s)."""


def _bin_widths(omega_rad_s: np.ndarray) -> np.ndarray:
    """Widths (rad/s) of the bins about geometrically spaced frequencies: edges at the geometric means of
    neighbours, the end bins as wide as their inner halves' mirror."""
    edges = np.sqrt(omega_rad_s[1:] * omega_rad_s[:-1])
    ratio = omega_rad_s[1] / omega_rad_s[0]
    edges = np.concatenate([[omega_rad_s[0] / math.sqrt(ratio)], edges, [omega_rad_s[-1] * math.sqrt(ratio)]])
    return np.diff(edges)


def _body_from_specification(
    trim_state: np.ndarray, h_agl_m: float, wind_ned_mps: tuple[float, float, float]
) -> np.ndarray:
    """6 × 7 map of a gust in the specification's axes (u, v, w m/s; p, q, r, r_u rad/s) to body axes
    (u, v, w, p, q, r) at the trim's attitude (``gust_to_body`` is linear in the gust)."""
    q = tuple(float(v) for v in trim_state[6:10])
    columns = []
    for j in range(7):
        unit = [0.0] * 7
        unit[j] = 1.0
        columns.append(gust_to_body(Gust(*unit), h_agl_m, q, wind_ned_mps)[:6])  # type: ignore[arg-type]
    return np.array(columns, dtype=float).T


def equivalent_stick_disturbance(
    motion: AircraftMotion,
    turbulence: TurbulenceConfig,
    trim_state: np.ndarray | tuple[float, ...],
    wind_ned_mps: tuple[float, float, float] = (0.0, 0.0, 0.0),
    omega_rad_s: np.ndarray = LINES_RAD_S,
) -> Lines:
    """The turbulence ``turbulence`` as lines of an equivalent disturbance on the task's stick (normalised
    stick units) for the linearised airframe ``motion`` about ``trim_state`` (13 rigid-body states, flat
    Earth: height above ground −x[2]) in the mean wind ``wind_ned_mps`` (NED, m/s), at ``omega_rad_s``
    (geometric; module doc)."""
    x0 = np.asarray(trim_state, dtype=float)
    h_agl_m = -float(x0[2])
    airspeed = max(float(np.linalg.norm(x0[3:6])), 1.0)
    span = turbulence.wingspan_m
    s = scales(h_agl_m, turbulence.model, turbulence.severity)
    w = np.asarray(omega_rad_s, dtype=float)
    eye = np.eye(motion.a.shape[0])
    inputs = np.column_stack([motion.b, motion.gust_input])
    response = np.stack(
        [motion.angle @ np.linalg.solve(np.exp(1j * wk * motion.dt_s) * eye - motion.a, inputs) for wk in w]
    )
    element, gust = response[:, 0], response[:, 1:] @ _body_from_specification(x0, h_agl_m, wind_ned_mps)
    jw = 1j * w
    pitch_lag_s, yaw_lag_s = rate_gust_lags_s(span, airspeed)
    yaw_filter = jw / airspeed / (1 + jw * yaw_lag_s)  # r (and r_u) per unit v (u)
    chains = (  # (the angle's response per unit of the chain's velocity, its velocity's component)
        (gust[:, 0] + gust[:, 6] * yaw_filter, "u"),
        (gust[:, 1] + gust[:, 5] * yaw_filter, "v"),
        (gust[:, 2] - gust[:, 4] * jw / airspeed / (1 + jw * pitch_lag_s), "w"),
        (gust[:, 3], "p"),
    )
    psd = sum(
        np.abs(h / element) ** 2 * spectrum(turbulence.model, c, w, s, airspeed, span) for h, c in chains
    )
    return Lines(w, np.sqrt(2 * psd * _bin_widths(w)))
