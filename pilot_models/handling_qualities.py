"""Handling-qualities criteria on a pitch-attitude transfer function θ/δ, and PIO detection.

Every criterion takes the aircraft's pitch attitude per pilot pitch command as an ``lti`` or ``(num,
den)``, with the positive sense (a nose-up command gives nose-up attitude: negate θ/δe for a
trailing-edge-down-positive elevator), and an optional pure time delay ``delay_s`` (s) added exactly in
the frequency response. Figures and boundaries are those of REFERENCES.md (package README):

* Neal–Smith (AFFDL-TR-70-74): pilot Kp e^(−0.3s)(Tp1 s+1)/(Tp2 s+1) closing the attitude loop with
  −90° closed-loop phase at ωBW, at most 3 dB of droop up to ωBW, a stable loop and the least resonant
  peak; Level from the digitised boundaries (linearly extrapolated beyond their ends).
* Bandwidth and phase delay (MIL-STD-1797A definitions): ωBW = min(ω at −135°, ω where the gain is
  6 dB above the gain at ω180); τp = −(Φ(2ω180) + 180°)/(57.3·2ω180); without a −180° crossing (no
  delay, second-order short period) τp = 0 and ωBW is the phase bandwidth.
* Smith–Geddes: S = slope of |θ/δ| in dB/octave between 1 and 6 rad/s, ωc = 6 + 0.24 S, phase there.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import optimize, signal

from pilot_models.lti import closed_loop_unstable_poles, continuous_response, pole_counts

COOPER_HARPER_BY_LEVEL = {1: (1.0, 3.5), 2: (3.5, 6.5), 3: (6.5, 9.0)}
"""Cooper–Harper rating range of each Level (NASA TN D-5153)."""

NEAL_SMITH_LEVEL_1 = ((-30.0, -5.0), (-15.0, 3.0), (30.0, 3.0), (45.0, 2.0), (90.0, -17.0))
"""Level 1/2 boundary (pilot compensation deg, resonant peak dB), NASA's digitisation [secondary]."""
NEAL_SMITH_LEVEL_2 = ((-30.0, 12.19), (90.0, 5.44))
"""Level 2/3 boundary (pilot compensation deg, resonant peak dB) [secondary]."""
BANDWIDTH_LIMITS_RAD_S = (2.5, 1.5)
"""Least pitch bandwidth (rad/s) for Level 1 and Level 2, Category C [recalled, not in REFERENCES.md]."""
PHASE_DELAY_LIMITS_S = (0.12, 0.20)
"""Largest phase delay (s) for Level 1 and Level 2 (REFERENCES.md) [recalled]."""
SMITH_GEDDES_LEVEL_LIMITS_DEG = (-130.0, -165.0)
"""Least phase at the Smith–Geddes frequency for Level 1 and 2: the lenient ends of REFERENCES.md's
−123…−130° and −148…−165° [secondary]."""
SMITH_GEDDES_CH = ((-240.0, 9.2), (-180.0, 8.0), (-140.0, 3.7), (-80.0, 2.5))
"""Average Cooper–Harper rating against the phase at the Smith–Geddes frequency [secondary]."""

PitchTF = signal.lti | tuple


def _system(pitch: PitchTF) -> signal.lti:
    return signal.lti(*pitch) if isinstance(pitch, tuple) else pitch


def _response(pitch: PitchTF, delay_s: float, omega: np.ndarray) -> np.ndarray:
    return continuous_response(_system(pitch), omega) * np.exp(-1j * omega * delay_s)


def _phase_deg(pitch: PitchTF, delay_s: float, omega: np.ndarray) -> np.ndarray:
    """Unwrapped phase (deg) of the response on the increasing grid ``omega``, on the branch that ends at
    −90° × (poles − zeros) at high frequency (where a rational response with positive leading
    coefficients must end), minus ω·delay. Unwrapping from the low end instead depends on the sign of
    the static gain (a phugoid or a spiral mode puts it at 0° or ±180°)."""
    system = _system(pitch).to_tf()
    tail = np.logspace(np.log10(omega[-1]), np.log10(omega[-1]) + 4, 400)[1:]
    phase = np.unwrap(np.angle(continuous_response(system, np.concatenate([omega, tail]))))
    relative_degree = len(np.trim_zeros(system.den, "f")) - len(np.trim_zeros(system.num, "f"))
    turns = np.round((phase[-1] + relative_degree * np.pi / 2) / (2 * np.pi))
    return np.degrees(phase[: len(omega)] - 2 * np.pi * turns - omega * delay_s)


def _poles(pitch: PitchTF) -> tuple[int, int]:
    """(free integrators, right-half-plane poles) of a transfer function."""
    return pole_counts(_system(pitch).poles)


def _interp_extrapolated(x: float, points: tuple[tuple[float, float], ...]) -> float:
    xs, ys = np.array(points).T
    if x < xs[0]:
        return float(ys[0] + (x - xs[0]) * (ys[1] - ys[0]) / (xs[1] - xs[0]))
    if x > xs[-1]:
        return float(ys[-1] + (x - xs[-1]) * (ys[-1] - ys[-2]) / (xs[-1] - xs[-2]))
    return float(np.interp(x, xs, ys))


def _first_crossing(omega: np.ndarray, y: np.ndarray, level: float) -> float | None:
    """First ω (log-interpolated) where y falls through ``level``."""
    idx = np.nonzero((y[:-1] >= level) & (y[1:] < level))[0]
    if not len(idx):
        return None
    i = idx[0]
    frac = (y[i] - level) / (y[i] - y[i + 1])
    return float(np.exp(np.log(omega[i]) + frac * np.log(omega[i + 1] / omega[i])))


@dataclass(frozen=True)
class NealSmith:
    """Neal–Smith result: pilot Kp, Tp1, Tp2 (s), compensation phase (deg), peak and droop (dB), Level."""

    gain: float
    lead_s: float
    lag_s: float
    compensation_deg: float
    resonant_peak_db: float
    droop_db: float
    level: int

    @property
    def cooper_harper(self) -> tuple[float, float]:
        """Cooper–Harper range of the Level."""
        return COOPER_HARPER_BY_LEVEL[self.level]


def neal_smith_boundary(level: int, compensation_deg: float) -> float:
    """Resonant peak (dB) on the boundary between ``level`` and ``level`` + 1 (1 or 2) at a compensation
    (deg); the digitised boundaries, linearly extrapolated beyond their ends. Level 1 also needs a
    compensation ≥ −30°."""
    return _interp_extrapolated(compensation_deg, {1: NEAL_SMITH_LEVEL_1, 2: NEAL_SMITH_LEVEL_2}[level])


def neal_smith_level(compensation_deg: float, resonant_peak_db: float) -> int:
    """Level of a point on the Neal–Smith chart."""
    if resonant_peak_db <= neal_smith_boundary(1, compensation_deg) and -30 <= compensation_deg:
        return 1
    return 2 if resonant_peak_db <= neal_smith_boundary(2, compensation_deg) else 3


PILOT_DELAY_S = 0.3
"""Neal–Smith pilot's time delay (s), AFFDL-TR-70-74."""


def neal_smith(pitch: PitchTF, delay_s: float = 0.0, bandwidth_rad_s: float = 3.5) -> NealSmith:
    """Neal–Smith criterion at the bandwidth ``bandwidth_rad_s`` (rad/s; 3.5: fighters, Category A).

    The pilot Kp e^(−0.3s)(Tp1 s+1)/(Tp2 s+1) gives −90° closed-loop phase at ωBW (for each Tp1, Tp2
    that fixes Kp: the open loop must lie on the −90° locus L = −jt/(1+jt) there), keeps the droop, the
    largest fall of |θ/θc| below 0 dB up to ωBW, within 3 dB, closes a stable loop (Nyquist, delays
    exact) and, of all such lead/lags, gives the least resonant peak max|θ/θc| (the pilot's objective in
    MIL-STD-1797A's account of the criterion [recalled]). Search: a grid over log10 Tp1, log10 Tp2 in
    [−2, 1] (Tp in s), then Nelder–Mead from the best point inside that box. The compensation is the
    lead/lag's phase at ωBW. ValueError if no lead/lag meets the three conditions."""
    if not bandwidth_rad_s > 0 or not delay_s >= 0:
        raise ValueError(f"Neal–Smith: bandwidth must be > 0 and delay ≥ 0, got {bandwidth_rad_s}, {delay_s}")
    omega = np.sort(np.append(np.logspace(-3, np.log10(100 * bandwidth_rad_s), 3000), bandwidth_rad_s))
    at_bw = int(np.searchsorted(omega, bandwidth_rad_s))
    aircraft = _response(pitch, delay_s + PILOT_DELAY_S, omega)
    integrators, unstable = _poles(pitch)
    s = 1j * omega

    def design(log_lead_lag: np.ndarray) -> tuple[float, np.ndarray] | None:
        lead, lag = 10.0 ** np.asarray(log_lead_lag)
        shape = (lead * s + 1) / (lag * s + 1) * aircraft
        excess = -np.pi / 2 - np.angle(shape[at_bw])  # a = −90° − ∠L(ωBW), must lie in (0, 90°)
        if not 0 < excess < np.pi / 2:
            return None
        open_loop = np.sin(excess) / abs(shape[at_bw]) * shape
        if abs(open_loop[-1]) > 0.5 or closed_loop_unstable_poles(open_loop, integrators, unstable):
            return None
        return float(np.sin(excess) / abs(shape[at_bw])), open_loop / (1 + open_loop)

    def cost(log_lead_lag: np.ndarray) -> float:
        found = design(log_lead_lag) if np.all(np.abs(np.asarray(log_lead_lag) + 0.5) <= 1.5) else None
        if found is None:
            return np.inf
        closed_db = 20 * np.log10(np.abs(found[1]))
        return float(closed_db.max() + 100 * max(0.0, -closed_db[: at_bw + 1].min() - 3.0))

    grid = [np.array([a, b]) for a in np.linspace(-2, 1, 31) for b in np.linspace(-2, 1, 31)]
    costs = np.array([cost(x) for x in grid])
    feasible = [
        k for k in np.argsort(costs) if np.isfinite(costs[k]) and -_min_db(design(grid[k]), at_bw) <= 3.0
    ]
    if not feasible:
        raise ValueError(
            f"Neal–Smith: no pilot lead/lag gives −90° at {bandwidth_rad_s} rad/s with ≤ 3 dB droop "
            "and a stable loop"
        )
    best = optimize.minimize(
        cost, grid[feasible[0]], method="Nelder-Mead", options={"xatol": 1e-5, "fatol": 1e-6}
    )
    x = (
        best.x
        if best.fun <= costs[feasible[0]] and -_min_db(design(best.x), at_bw) <= 3.0 + 1e-3
        else (grid[feasible[0]])
    )
    gain, closed = design(x)
    lead, lag = 10.0**x
    closed_db = 20 * np.log10(np.abs(closed))
    w = bandwidth_rad_s
    comp_deg = float(np.degrees(np.arctan(w * lead) - np.arctan(w * lag)))
    peak = float(closed_db.max())
    return NealSmith(
        gain, float(lead), float(lag), comp_deg, peak, float(-closed_db[: at_bw + 1].min()),
        neal_smith_level(comp_deg, peak),
    )  # fmt: skip


def _min_db(found: tuple[float, np.ndarray] | None, at_bw: int) -> float:
    """Lowest closed-loop gain (dB) up to ωBW of a Neal–Smith design (−inf if none)."""
    return -np.inf if found is None else float(20 * np.log10(np.abs(found[1][: at_bw + 1])).min())


@dataclass(frozen=True)
class Bandwidth:
    """Bandwidth criterion: ωBW (rad/s), which limit set it, ω180 (rad/s or None), τp (s), Level."""

    bandwidth_rad_s: float
    limited_by: str
    omega_180_rad_s: float | None
    phase_delay_s: float
    level: int

    @property
    def cooper_harper(self) -> tuple[float, float]:
        """Cooper–Harper range of the Level."""
        return COOPER_HARPER_BY_LEVEL[self.level]


def bandwidth(
    pitch: PitchTF,
    delay_s: float = 0.0,
    bandwidth_limits_rad_s: tuple[float, float] = BANDWIDTH_LIMITS_RAD_S,
    phase_delay_limits_s: tuple[float, float] = PHASE_DELAY_LIMITS_S,
) -> Bandwidth:
    """MIL-STD-1797A bandwidth and phase delay. Level 1 needs ωBW ≥ limits[0] and τp ≤ limits[0], Level 2
    the second values. Default ωBW limits 2.5/1.5 rad/s (Category C) are recalled, not in REFERENCES.md;
    the τp limits are REFERENCES.md's 0.12/0.20 s."""
    omega = np.logspace(-2, 2.5, 4000)
    h = _response(pitch, delay_s, omega)
    phase = _phase_deg(pitch, delay_s, omega)
    gain_db = 20 * np.log10(np.abs(h))
    w135 = _first_crossing(omega, phase, -135.0)
    w180 = _first_crossing(omega, phase, -180.0)
    candidates = {}
    if w135 is not None:
        candidates["phase"] = w135
    tau_p = 0.0
    if w180 is not None:
        g180 = float(np.interp(np.log(w180), np.log(omega), gain_db))
        w_gain = _first_crossing(omega, gain_db, g180 + 6.0)
        if w_gain is not None:
            candidates["gain"] = w_gain
        phase_2w = float(np.interp(np.log(2 * w180), np.log(omega), phase))
        tau_p = -(phase_2w + 180.0) / (57.3 * 2 * w180)
    if not candidates:
        raise ValueError("bandwidth: the pitch response never reaches −135° of phase below 300 rad/s")
    limited_by = min(candidates, key=candidates.get)
    w_bw = candidates[limited_by]
    level = 3
    for lvl, (w_min, tau_max) in (
        (2, (bandwidth_limits_rad_s[1], phase_delay_limits_s[1])),
        (1, (bandwidth_limits_rad_s[0], phase_delay_limits_s[0])),
    ):
        if w_bw >= w_min and tau_p <= tau_max:
            level = lvl
    return Bandwidth(w_bw, limited_by, w180, float(tau_p), level)


@dataclass(frozen=True)
class SmithGeddes:
    """Smith–Geddes: slope S (dB/octave), criterion frequency (rad/s), phase there (deg), Level, CH."""

    slope_db_per_octave: float
    criterion_frequency_rad_s: float
    phase_deg: float
    level: int
    average_cooper_harper: float

    @property
    def cooper_harper(self) -> tuple[float, float]:
        """Cooper–Harper range of the Level."""
        return COOPER_HARPER_BY_LEVEL[self.level]


def smith_geddes(
    pitch: PitchTF,
    delay_s: float = 0.0,
    level_limits_deg: tuple[float, float] = SMITH_GEDDES_LEVEL_LIMITS_DEG,
) -> SmithGeddes:
    """Smith–Geddes PIO criterion. Level 1 if the phase at ωc is above ``level_limits_deg[0]``, Level 2
    above ``[1]``: REFERENCES.md gives −123…−130° and −148…−165°; the defaults take the lenient ends."""
    ends = np.array([1.0, 6.0])
    gains = 20 * np.log10(np.abs(_response(pitch, delay_s, ends)))
    slope = float((gains[1] - gains[0]) / np.log2(6.0))
    omega_c = 6.0 + 0.24 * slope
    if omega_c <= 0:
        raise ValueError(f"Smith–Geddes: slope {slope:.1f} dB/octave gives no positive criterion frequency")
    omega = np.logspace(-2, np.log10(max(omega_c, 6.0) * 1.01), 2000)
    phase = float(np.interp(np.log(omega_c), np.log(omega), _phase_deg(pitch, delay_s, omega)))
    level = 1 if phase >= level_limits_deg[0] else 2 if phase >= level_limits_deg[1] else 3
    ch = float(np.interp(phase, *np.array(SMITH_GEDDES_CH).T))
    return SmithGeddes(slope, omega_c, phase, level, ch)


PEAK_REFINEMENT_POINTS = 41
"""Frequencies tried between the FFT bins either side of the response's strongest bin, for its peak."""


def _lines(signals: np.ndarray, dt_s: float, omega_rad_s: float) -> np.ndarray:
    """The Fourier lines of each row of ``signals`` (sampled every ``dt_s``) at ``omega_rad_s``."""
    return signals @ np.exp(-1j * omega_rad_s * dt_s * np.arange(signals.shape[-1]))


def _peak_frequency(segment: np.ndarray, dt_s: float, bin_rad_s: float, spacing_rad_s: float) -> float:
    """The frequency of the windowed ``segment``'s spectral peak near the FFT bin ``bin_rad_s``, from
    its transform on a grid of :data:`PEAK_REFINEMENT_POINTS` within one bin ``spacing_rad_s`` either
    side: an 8 s window's bins are 0.79 rad/s apart, and near a short period the aircraft's phase moves
    by tens of degrees over that, too much for the loop test at the nearest bin."""
    grid = np.linspace(
        max(bin_rad_s - spacing_rad_s, 1e-6), bin_rad_s + spacing_rad_s, PEAK_REFINEMENT_POINTS
    )
    times = dt_s * np.arange(segment.size)
    power = np.abs(np.exp(-1j * np.outer(grid, times)) @ segment)
    return float(grid[np.argmax(power)])


PIO_PHASE_TOLERANCE_DEG = 40.0
"""How far from 180° behind the pilot's input the response may be in a PIO by the time-history tests
alone (deg): a synchronous pilot, nearly a gain at the PIO frequency (u = −Yp·y puts y 180° − ∠Yp behind
u). Wider, they take a pilot rejecting a disturbance (≈ 150–170° behind) for a PIO as readily."""
PIO_LOOP_PHASE_TOLERANCE_DEG = 60.0
"""The same with the loop test (deg): a pilot whose phase at the PIO frequency is within ±60° of a gain's
(lag and delay put the response 120–150° behind: 139° with the crossover model on the Navion with its
short period's damping cut to 0.3), where the loop test tells a PIO from a disturbance rejected. Not
wider: the loop test cannot tell a PIO from the pilot following a target (all of the response is then
the input's, as in a PIO), and there the response lags by the aircraft's phase alone (97° on the
Navion at 0.8 rad/s)."""


@dataclass(frozen=True)
class PioDetection:
    """Result of PIO detection: category ("I", "II" or None), frequency (rad/s), phase of the response
    behind the input (deg), amplitude (response units), how long it held (s), from when (s from the
    first sample) and the share of that time the rate limit was active (0..1)."""

    category: str | None
    frequency_rad_s: float
    phase_deg: float
    amplitude: float
    sustained_s: float
    start_s: float = 0.0
    rate_limited_share: float = 0.0
    loop_test_share: float = 0.0
    """Share of the PIO's windows that were also judged by the loop test (0..1; ``detect_pio``)."""

    @property
    def detected(self) -> bool:
        """True if a PIO was found."""
        return self.category is not None


def detect_pio(
    dt_s: float,
    pilot_input: np.ndarray,
    response: np.ndarray,
    rate_limited: np.ndarray | None = None,
    amplitude_threshold: float = np.radians(2.0),
    window_s: float = 8.0,
    min_duration_s: float = 8.0,
    phase_tolerance_deg: float | None = None,
    band_rad_s: tuple[float, float] = (1.5, 12.0),
    dominance: float = 0.5,
    aircraft: PitchTF | None = None,
    aircraft_input: np.ndarray | None = None,
    loop_phase_tolerance_deg: float = 20.0,
    linear: np.ndarray | None = None,
) -> PioDetection:
    """PIO in time histories: in windows of ``window_s`` (stepping by a quarter window) the response's
    dominant frequency in ``band_rad_s`` (its strongest FFT bin, the peak then found between the bins
    either side: :func:`_peak_frequency`) must carry ≥ ``dominance`` of the band's power, an amplitude
    ≥ ``amplitude_threshold`` (response units, e.g. rad) and a phase of response behind input within
    ``phase_tolerance_deg`` of 180° (None: :data:`PIO_PHASE_TOLERANCE_DEG`, or with the loop test below
    :data:`PIO_LOOP_PHASE_TOLERANCE_DEG`); held over ≥ ``min_duration_s`` this is a PIO, category II if the
    actuator rate limit was active over ≥ 10 % of it, category I otherwise.

    Those tests alone cannot tell a PIO from a pilot rejecting a disturbance (turbulence): with the
    pilot closing the loop, u = −Yp·y either way, so y lags u by 180° − ∠Yp, near 180° wherever the
    pilot is nearly a gain. Given the ``aircraft``'s response to its input (θ/δ or φ/δ, an ``lti`` or
    ``(num, den)``, positive sense) and what it received (``aircraft_input``: the surface command after
    the actuator's limits; the pilot input if not given), the window must also show the loop at neutral
    stability: R = Yc(jω)·A(jω)/Y(jω) equals −Yp·Yc, so ∠R = 180° + ∠(Yp·Yc) is the loop's phase margin
    at that frequency: 0 in a PIO (Yp·Yc = −1), 45–90° for a pilot rejecting a disturbance below
    crossover (the crossover model on the Navion). ``loop_phase_tolerance_deg`` is the largest |∠R|
    (deg) taken as a PIO. With it the phase test need not assume a synchronous pilot, and its default
    widens to take a pilot with lag or delay, whose response is less than 180° behind its input.
    ``linear`` (a flag per sample; None: all) says where the aircraft's linear response is trusted: a
    window with an untrusted sample is judged by the time-history tests alone, so a PIO that grows
    beyond the linear aircraft is found by the loop test while it can be, and followed by the other
    tests after (``PioDetection.loop_test_share``)."""
    plain_tolerance = PIO_PHASE_TOLERANCE_DEG if phase_tolerance_deg is None else phase_tolerance_deg
    loop_tolerance = PIO_LOOP_PHASE_TOLERANCE_DEG if phase_tolerance_deg is None else phase_tolerance_deg
    trusted_samples = np.ones(len(response), bool) if linear is None else np.asarray(linear, bool)
    x = np.asarray(pilot_input, dtype=float)
    y = np.asarray(response, dtype=float)
    a = x if aircraft_input is None else np.asarray(aircraft_input, dtype=float)
    limited = np.zeros(len(y), bool) if rate_limited is None else np.asarray(rate_limited, bool)
    n = round(window_s / dt_s)
    if len(x) != len(y) or len(limited) != len(y) or len(a) != len(y) or len(trusted_samples) != len(y):
        raise ValueError(
            "pilot input, aircraft input, response, rate-limit and linear flags must have the same length"
        )
    hop = max(n // 4, 1)
    freqs = np.fft.rfftfreq(n, dt_s) * 2 * np.pi
    band = (freqs >= band_rad_s[0]) & (freqs <= band_rad_s[1])
    window = np.hanning(n)
    run_start, best = None, PioDetection(None, 0.0, 0.0, 0.0, 0.0)
    hits = []
    for start in range(0, len(y) - n + 1, hop):
        seg_x, seg_y, seg_a = (
            (s[start : start + n] - s[start : start + n].mean()) * window for s in (x, y, a)
        )
        power = np.abs(np.fft.rfft(seg_y)[band]) ** 2
        k = np.argmax(power)
        w = _peak_frequency(seg_y, dt_s, freqs[band][k], freqs[1])
        fy, fx, fa = _lines(np.vstack([seg_y, seg_x, seg_a]), dt_s, w)
        amplitude = 2 * np.abs(fy) / window.sum()
        lag = np.degrees(np.angle(fy / fx)) if abs(fx) > 0 else 0.0
        loop_tested = aircraft is not None and bool(trusted_samples[start : start + n].all())
        ok = (
            power[k] >= dominance * power.sum()
            and amplitude >= amplitude_threshold
            and abs(abs(lag) - 180.0) <= (loop_tolerance if loop_tested else plain_tolerance)
        )
        if ok and loop_tested:
            ratio = _response(aircraft, 0.0, np.array([w]))[0] * fa / fy
            ok = abs(np.degrees(np.angle(ratio))) <= loop_phase_tolerance_deg
        hits.append((ok, loop_tested, start, float(w), float(lag), float(amplitude)))
    tested = windows = 0
    for ok, loop_tested, start, w, lag, amp in hits:
        if ok and run_start is None:
            run_start, tested, windows = start, 0, 0
        if not ok:
            run_start = None
            continue
        tested, windows = tested + loop_tested, windows + 1
        duration = (start + n - run_start) * dt_s
        if duration >= min_duration_s and duration > best.sustained_s:
            share = limited[run_start : start + n].mean()
            category = "II" if share >= 0.1 else "I"
            best = PioDetection(
                category, w, lag, amp, duration, run_start * dt_s, float(share), tested / windows
            )
    return best
