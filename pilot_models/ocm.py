"""The Kleinman–Baron–Levison optimal-control pilot model (OCM), stepped at the loop rate.

The pilot (Kleinman, Baron & Levison 1970; Levison's later practice [recalled]):

* has an internal model of the controlled element and of the forcing it has learnt (disturbance at the
  element input, target on the error; each white noise through a filter of the forcing's spectrum, by
  default that of the standard forcing functions, ``FORCING_MODEL``), the element reduced to its
  dominant realisation (``ControlledElement.dominant``: an airframe's position and heading, which θ or φ
  do not see, drop out, and the modes its attitude barely carries, such as the C172's lateral modes in
  its pitch attitude through its products of inertia);
* observes the displayed error e and its rate ė (a backward difference of e at the loop rate), each with
  white observation noise, delayed by τ (a delay line of round(τ/dt) samples);
* estimates the delayed state with a steady-state Kalman filter (the motor noise is its process noise
  beside the forcing; the pilot knows the commands it gave), predicts it over the delay with them, and
  commands the control that minimises E{e² + q_ė·ė² + g·u̇²}. The optimal law u̇ = −l_u·u − l_x·x̂ is
  read as KBL read it: a neuromotor lag TN·u̇ + u = u_c + v_u with TN = 1/l_u acting on the actual
  control (the muscle's own dynamics), commanded u_c = −(l_x/l_u)·x̂, motor noise v_u on the command.
  The control-rate weight g is found so that 1/l_u is the TN asked for.

Noise levels, as KBL and Levison set them: observation noise intensity V_i = π·ρ_y·σ²_i of each observed
signal and motor noise V_u = π·ρ_u·σ²_u, with the variances those of the *closed loop* the pilot flies:
the delay line, the Kalman filter, predictor and LQR in place, on the element and the modelled forcing.
The variances depend on the noise intensities (through the Kalman gain and the noise the loop carries),
so they are iterated to a fixed point: noise → Kalman gain → closed-loop covariance → noise. The
covariance is exact for what ``step`` computes: the closed loop's one-step map (pilot state, element at
its time step, forcing shaping filters; noises as inputs) is built column by column from the step
functions themselves and its discrete Lyapunov equation solved, so the delay enters as the discrete
delay chain it is, with no Padé approximation. Scaling every forcing by a factor scales every variance
and noise intensity by its square and leaves the Kalman gain alone: the design does not depend on the
forcing's size, only on its spectral shape and the share of target and disturbance.

What KBL adjust per task: the cost's weights (here an error-rate weight q_ė beside the unit error weight;
0 by default: it moves the identified ωc a little and τe not at all, 0 → 0.3 s² takes K/s² from 3.44 to
3.26 rad/s at τe 0.35 s with the rate at −20 dB) and the noise ratios per observed signal, thresholds included
(``RATE_NOISE_DB``). The remnant the model produces is its own observation and motor noise; nothing in
it is fitted to an identification result.

On K the model crosses over below the crossover law's 4–6 rad/s with a wide margin (≈ 3 rad/s, 60–65°,
τe 0.16–0.18 s on the standard forcing; our measurements, tests/pilot_models/test_ocm.py): with the
forcing's power spread smoothly over the band, the optimal loop rejects it everywhere and keeps its
margin, whatever the noise ratios, τ and TN in KBL's ranges. How sharply the learnt spectrum ends sets
that margin. Flying and having learnt the forcing the law's figures were measured with, McRuer's
rectangular spectrum of bandwidth ωi 1.5–4 rad/s [recalled] (``forcing.rectangular_forcing``, a shelf
at a tenth up to 15 rad/s to identify above ωi; learnt as ``forcing.rectangular_forcing_model``, an
8th-order Butterworth at ωi with or without the shelf), the margin on K falls to 27–52° identified
(31–42° described) but ωc follows ωi at ωc·τe ≤ 0.8 rad, where the ranges need ≥ 1.0: identified ωc
2.5–2.8 rad/s at τe 0.29–0.31 s for ωi 1.5 (shelf not learnt; learnt, the design has no fixed point),
3.4–3.9 rad/s at 0.18–0.22 s for 2.5, 4.8–5.4 rad/s at 0.11–0.14 s for 4 (16 repetitions, noise seeds
3–5, forcing seeds 1 and 2); described, ωc·τe 0.63–0.80 rad over ωi 1.5–4 rad/s, Butterworth orders
4–12 and shelf levels 0–0.1. It meets the ωc range or the τe range, never both (our measurements,
``.venv/bin/python bench/bench_ocm_mcruer_forcing.py``). On K/s the same forcing gives 3.1–5.2 rad/s at
τe 0.20–0.32 s (in the ranges at ωi 2.5; ωc·τe ≈ 1.0–1.1); on K/s² a describing function in the
ranges (2.4–2.7 rad/s, τe 0.42–0.47 s, PM 16–26°), identified so at ωi 4 (2.36–2.50 rad/s, τe
0.41–0.43 s), but at ωi ≤ 2.5 rad/s the shelf at a tenth is too weak against the model's remnant to
identify it (ωc 2.0–3.9 rad/s, τe 0.34–0.65 s across seeds, one phase wrapped).

The time step matters on K alone: the displayed error's rate there carries the motor noise through the
neuromotor lag at once (ė = ḟ − K·u̇, and u̇ holds v_u/TN), so its closed-loop standard deviation, and
with it the rate's observation noise, grows as the step shrinks (14.1, 18.8, 25.8 at 20, 10, 5 ms); the
described loop hardly moves (ωc 3.00–3.02 rad/s, PM 64.9–62.3°, τe 0.150–0.163 s). On K/s and K/s² the
variances converge (within 7 % from 20 to 5 ms; ωc 4.21–4.35 and 2.47–2.50 rad/s).
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy import linalg, signal

from pilot_models import forcing
from pilot_models.elements import ControlledElement, from_lti
from pilot_models.synthetic import _check_dt, delay_samples

RATE_NOISE_DB: dict[int, float] = {0: -20.0, 1: -20.0, 2: -10.0}
"""Observation noise ratio ρ_ė (dB) of the error rate by free integrators of the element near crossover
(K, K/s, K/s²); the error's is ``observation_noise_db``. KBL's −20 dB on both, except on K/s², where the
rate's −10 dB stands for an indifference threshold on the error rate, represented as KBL represent
thresholds (a describing-function gain N on the channel: noise ratio ρ/N², here N² = 0.1). Our choice,
made for K/s² by identification (at −20 dB the identified τe is 0.35 s, below the 0.4–0.5 s of
REFERENCES.md)."""

FORCING_BANDWIDTH_RAD_S = max(forcing.DISTURBANCE_MULTIPLES) * 2 * np.pi / forcing.MEASUREMENT_TIME_S
"""Highest frequency of the standard forcing functions (17.3 rad/s), where the learnt spectrum ends."""

_ROLL_OFF = np.polymul([1 / FORCING_BANDWIDTH_RAD_S, 1], [1 / FORCING_BANDWIDTH_RAD_S, 1])
FORCING_MODEL: tuple[tuple[float, ...], tuple[float, ...]] = (
    forcing.SHAPING_FILTER[0],
    tuple(float(c) for c in np.polymul(forcing.SHAPING_FILTER[1], _ROLL_OFF)),
)
"""The forcing the pilot has learnt by default (numerator, denominator in s; white noise through it): the
standard forcing's shape (1+0.1s)²/(1+0.8s)² (``forcing.SHAPING_FILTER``; flat at 1/64 from ≈ 10 rad/s)
with a double pole at ``FORCING_BANDWIDTH_RAD_S``, where the sum of sines stops (that roll-off is ours;
KBL model the forcing by a filter matching its spectrum)."""

NOISE_ITERATIONS = 200
"""Most iterations of the noise fixed point before the design gives up (it converges geometrically)."""
NOISE_TOLERANCE = 1e-5
"""Largest relative change of the closed-loop variances at which the noise fixed point is reached."""


@dataclass
class OptimalControlPilotState:
    """Mutable state of an ``OptimalControlPilot``: delay lines (ring buffers at ``index``), the Kalman
    filter's prior, the last displayed error, the control u and the noise generator; the loop's ticks
    per pilot sample, the ticks counted and the control held between samples."""

    dt_s: float
    observations: np.ndarray
    commands: np.ndarray
    index: int
    z_predicted: np.ndarray
    previous_error: float | None
    u: float
    rng: np.random.Generator
    ticks_per_sample: int = 1
    tick: int = 0
    held: float = 0.0


@dataclass(frozen=True)
class OptimalControlPilot:
    """KBL optimal-control model, designed for one time step ``dt_s``; see ``optimal_control_model``.

    Internal model z[k+1] = phi z[k] + gamma u_c[k] (z: the reduced element's discrete state and last
    input, u with its neuromotor lag, forcing filter states, the last error); observations [e, ė] =
    c_obs z; ``kalman_gain`` for the delayed state; the command u_c = −command_gain·ẑ[k] with the
    estimate carried over the delay, ẑ[k] = phi^d ẑ[k−d] + Σ phi^(d−1−j) gamma u_c[k−d+j], so
    u_c = −delayed_gain·ẑ[k−d] − history_gain·(u_c[k−d], ..., u_c[k−1]). Noise standard deviations
    are per sample (displayed-error units and units/s; control units)."""

    dt_s: float
    delay_steps: int
    phi: np.ndarray
    gamma: np.ndarray
    c_obs: np.ndarray
    kalman_gain: np.ndarray
    delayed_gain: np.ndarray
    history_gain: np.ndarray
    observation_noise_std: np.ndarray
    motor_noise_std: float
    neuromotor_lag_s: float
    noise: bool = True
    name: str = field(default="optimal control model")
    closed_loop_std: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """Standard deviations of e, ė and u in the closed loop the noise levels were set from (displayed
    error units, units/s, control units)."""

    def initial_state(self, dt_s: float, seed: int = 0) -> OptimalControlPilotState:
        """Fresh state at rest for a loop at ``dt_s``: the design time step or a whole fraction of it (the
        pilot then samples the error every ``dt_s``-th tick and holds its control between, exactly as
        designed: its internal model is the element at the design step with a held input); ``seed``
        seeds the noises."""
        ticks = round(self.dt_s / dt_s) if dt_s > 0 else 0
        if ticks < 1 or abs(ticks * dt_s - self.dt_s) > 1e-9 * self.dt_s:
            raise ValueError(
                f"pilot was designed for dt = {self.dt_s} s; a loop at dt = {dt_s} s does not divide it"
            )
        return OptimalControlPilotState(
            dt_s,
            np.zeros((self.delay_steps, 2)),
            np.zeros(self.delay_steps),
            0,
            np.zeros(self.phi.shape[0]),
            None,
            0.0,
            np.random.default_rng(seed),
            ticks,
        )

    def step(self, state: OptimalControlPilotState, displayed_error: float, dt_s: float) -> float:
        """The control for this tick; advances ``state`` in place."""
        _check_dt(state.dt_s, dt_s)
        if state.tick % state.ticks_per_sample:
            state.tick += 1
            return state.held
        state.tick += 1
        if self.noise:
            observation_noise = self.observation_noise_std * state.rng.standard_normal(2)
            motor_noise = self.motor_noise_std * state.rng.standard_normal()
        else:
            observation_noise, motor_noise = np.zeros(2), 0.0
        state.held = self.advance(state, displayed_error, observation_noise, motor_noise)
        return state.held

    def advance(
        self,
        state: OptimalControlPilotState,
        displayed_error: float,
        observation_noise: np.ndarray,
        motor_noise: float,
    ) -> float:
        """``step`` with the noise samples given (observation noise on [e, ė], motor noise on the
        command): the control u[k], which does not depend on this sample's error; advances ``state``."""
        prev = displayed_error if state.previous_error is None else state.previous_error
        obs = np.array([displayed_error, (displayed_error - prev) / self.dt_s]) + observation_noise
        state.previous_error = displayed_error
        i = state.index
        seen, command_then = state.observations[i].copy(), state.commands[i]
        state.observations[i] = obs
        z = state.z_predicted
        z_filtered = z + self.kalman_gain @ (seen - self.c_obs @ z)
        state.z_predicted = self.phi @ z_filtered + self.gamma * command_then
        d, old = self.delay_steps, state.commands  # old[i:], then old[:i]: commands from k−d to k−1
        history = self.history_gain[: d - i] @ old[i:] + self.history_gain[d - i :] @ old[:i]
        command = float(-self.delayed_gain @ z_filtered - history)
        state.commands[i] = command  # the pilot knows its command, not its motor noise
        state.index = (i + 1) % self.delay_steps
        u = state.u
        state.u = float(u + self.dt_s / self.neuromotor_lag_s * (command + motor_noise - u))
        return u

    def discrete_frequency_response(self, omega_rad_s: np.ndarray, dt_s: float) -> np.ndarray:
        """Hp(e^{jωdt}) = U/E of what ``step`` computes without its noises (the describing function)."""
        _check_dt(self.dt_s, dt_s)
        probe = self.initial_state(dt_s)
        size = _pack(probe).size
        a, b = _linear_map(lambda x, e: _pilot_one_step(self, x, e[0]), size, 1)
        c = np.zeros(size)
        c[-1] = 1.0  # u is the last packed entry
        z = np.exp(1j * np.asarray(omega_rad_s, dtype=float) * dt_s)
        eye = np.eye(size)
        return np.array([c @ np.linalg.solve(zk * eye - a, b[:, 0]) for zk in z])


def _pack(state: OptimalControlPilotState) -> np.ndarray:
    """The pilot's state as one vector, delay lines oldest first: observations, commands, Kalman prior,
    previous error, u."""
    i = state.index
    return np.concatenate(
        [
            np.roll(state.observations, -i, axis=0).ravel(),
            np.roll(state.commands, -i),
            state.z_predicted,
            [0.0 if state.previous_error is None else state.previous_error, state.u],
        ]
    )


def _unpack(pilot: OptimalControlPilot, vector: np.ndarray) -> OptimalControlPilotState:
    d, nz = pilot.delay_steps, pilot.phi.shape[0]
    cuts = np.cumsum([2 * d, d, nz, 1])
    obs, commands, z, prev, u = np.split(vector, cuts)
    rng = np.random.default_rng(0)
    return OptimalControlPilotState(pilot.dt_s, obs.reshape(d, 2).copy(), commands.copy(), 0, z.copy(),
                                    float(prev[0]), float(u[0]), rng)  # fmt: skip


def _pilot_one_step(
    pilot: OptimalControlPilot, vector: np.ndarray, error: float, noise: np.ndarray | None = None
) -> tuple[np.ndarray, float]:
    """One ``advance`` of the packed pilot state ``vector``; ``noise``: observation (2) and motor."""
    noise = np.zeros(3) if noise is None else noise
    state = _unpack(pilot, vector)
    u = pilot.advance(state, error, noise[:2], float(noise[2]))
    return _pack(state), u


def _linear_map(
    one_step: Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, float] | np.ndarray],
    size: int,
    inputs: int,
) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of a linear one-step map x' = A x + B w, from its columns (``one_step`` at unit vectors)."""

    def state_of(x: np.ndarray, w: np.ndarray) -> np.ndarray:
        out = one_step(x, w)
        return out[0] if isinstance(out, tuple) else out

    zero_x, zero_w = np.zeros(size), np.zeros(inputs)
    a = np.column_stack([state_of(e, zero_w) for e in np.eye(size)]) if size else np.zeros((0, 0))
    b = np.column_stack([state_of(zero_x, e) for e in np.eye(inputs)])
    return a, b


def _shaping_filter(model: tuple[tuple[float, ...], tuple[float, ...]]) -> tuple[np.ndarray, ...]:
    """(A, b, c) of the strictly proper shaping filter ``model`` = (numerator, denominator) in s."""
    num, den = (np.atleast_1d(np.asarray(p, dtype=float)) for p in model)
    if not len(den) > len(np.trim_zeros(num, "f")) > 0 or not np.all(np.roots(den).real < 0):
        raise ValueError(f"forcing model must be a stable, strictly proper filter, got {model}")
    a, b, c, _ = signal.tf2ss(num, den)
    # diagonal similarity balancing of the companion form: a high-order filter (McRuer's rectangular
    # spectrum, forcing.rectangular_forcing_model) otherwise leaves the noise fixed point at 1e-4 of
    # round-off, short of NOISE_TOLERANCE
    balanced, (scale, _) = linalg.matrix_balance(a, permute=False, separate=True)
    return balanced, b[:, 0] / scale, c[0] * scale


@dataclass(frozen=True)
class _Forcing:
    """The forcing the pilot has learnt (``kind``: disturbance or target), as its internal model and the
    closed-loop analysis hold it: shaped white noise at the loop rate (discrete filter ``phi``, ``gamma``
    of unit-variance white noise scaled to the forcing's standard deviation, output ``c``)."""

    kind: str
    phi: np.ndarray
    gamma: np.ndarray
    c: np.ndarray

    @property
    def order(self) -> int:
        """Number of filter states."""
        return self.c.size

    def rate_variance(self, dt_s: float) -> float:
        """Variance of the forcing's backward difference over ``dt_s`` (its units²/s²)."""
        x = linalg.solve_discrete_lyapunov(self.phi, np.outer(self.gamma, self.gamma))
        step = self.c @ (self.phi - np.eye(self.order))
        return float((step @ x @ step + (self.c @ self.gamma) ** 2) / dt_s**2)


def _forcing_slices(forcings: list[_Forcing], start: int = 0) -> list[slice]:
    """Where each forcing's filter states sit, one after the other from ``start``."""
    ends = start + np.cumsum([0, *(f.order for f in forcings)])
    return [slice(int(a), int(b)) for a, b in itertools.pairwise(ends)]


def _discrete_forcing(
    kind: str, std: float, model: tuple[tuple[float, ...], tuple[float, ...]], dt_s: float
) -> _Forcing:
    af, bf, cf = _shaping_filter(model)
    phi, gamma, *_ = signal.cont2discrete((af, bf[:, None], cf[None, :], np.zeros((1, 1))), dt_s)
    gamma = gamma[:, 0]
    x = linalg.solve_discrete_lyapunov(phi, np.outer(gamma, gamma))
    return _Forcing(kind, phi, gamma * std / np.sqrt(cf @ x @ cf), cf)


def _internal_model(
    element: ControlledElement, forcings: list[_Forcing]
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The pilot's internal model of the discrete loop, exactly as ``tracking.run_compensatory`` flies it:
    z = [element state (its discrete state and last input), u, forcing filter states, e[k−1]];
    z[k+1] = phi z[k] + gamma u̇[k] + noise_input·[forcing white noises (unit variance), u̇ noise];
    observations [e, (e − e[k−1])/dt] = c_obs z. The element gets u + fd held over the step; u
    integrates its rate u̇ (Euler, as ``advance``; the LQR is designed on this rate form, the neuromotor
    lag then read from it)."""
    dt = element.dt_s
    el = element.discrete
    n_el, n_f = el.order + 1, sum(f.order for f in forcings)
    nz = n_el + 1 + n_f + 1
    i_u, i_p = n_el, nz - 1
    phi = np.zeros((nz, nz))
    noise_input = np.zeros((nz, len(forcings) + 1))
    e_row = np.zeros(nz)
    e_row[: el.order] = -el.c
    e_row[el.order] = -el.d
    fd_row = np.zeros(nz)
    fd_row[i_u] = 1.0  # element input u + fd
    for j, (learnt, sl) in enumerate(zip(forcings, _forcing_slices(forcings, n_el + 1), strict=True)):
        phi[sl, sl] = learnt.phi
        noise_input[sl, j] = learnt.gamma
        (fd_row if learnt.kind == "disturbance" else e_row)[sl] = learnt.c
    phi[: el.order] = np.outer(el.b, fd_row)
    phi[: el.order, : el.order] += el.a
    phi[el.order] = fd_row
    phi[i_u, i_u] = 1.0
    phi[i_p] = e_row
    gamma = np.zeros(nz)
    gamma[i_u] = dt
    noise_input[i_u, -1] = dt
    rate_row = e_row / dt
    rate_row[i_p] -= 1 / dt
    return phi, gamma, noise_input, np.vstack([e_row, rate_row])


def _closed_loop_covariance(
    pilot: OptimalControlPilot, element: ControlledElement, forcings: list[_Forcing]
) -> tuple[np.ndarray, np.ndarray]:
    """Steady-state covariance of the closed loop of ``pilot`` on ``element`` with the forcing as shaped
    white noise, exact for the discrete loop of ``tracking.run_compensatory`` (without a rate limit).
    Returns the covariance and the rows giving e, ė (the pilot's backward difference) and u from the
    loop's state. ValueError if the loop is unstable."""
    n_el = element.initial_state().size
    n_f = sum(f.order for f in forcings)
    slices = _forcing_slices(forcings)
    n_p = _pack(pilot.initial_state(pilot.dt_s)).size
    cuts = np.cumsum([n_el, n_f])

    def signals(x: np.ndarray) -> tuple[float, float, np.ndarray, np.ndarray, np.ndarray]:
        el, fs, pv = np.split(x, cuts)
        f = {kind: 0.0 for kind in ("target", "disturbance")}
        for learnt, sl in zip(forcings, slices, strict=True):
            f[learnt.kind] = learnt.c @ fs[sl]
        return f["target"] - element.output(el), f["disturbance"], el, fs, pv

    def one_step(x: np.ndarray, w: np.ndarray) -> np.ndarray:
        e, fd, el, fs, pv = signals(x)
        pv, u = _pilot_one_step(pilot, pv, e, w[:3])
        el = element.step(el, u + fd)
        fs = fs.copy()
        for j, (learnt, sl) in enumerate(zip(forcings, slices, strict=True)):
            fs[sl] = learnt.phi @ fs[sl] + learnt.gamma * w[3 + j]
        return np.concatenate([el, fs, pv])

    size = n_el + n_f + n_p
    a, b = _linear_map(one_step, size, 3 + len(forcings))
    roots = np.linalg.eigvals(a)
    worst = roots[np.argmax(np.abs(roots))]
    if abs(worst) >= 1 - 1e-12:
        raise ValueError(
            f"optimal control model: its loop on {element.name} is unstable (closed-loop eigenvalue "
            f"{worst:.4f} of the one-step map at {pilot.dt_s} s)"
        )
    scale = np.concatenate([pilot.observation_noise_std, [pilot.motor_noise_std], np.ones(len(forcings))])
    bs = b * scale
    covariance = linalg.solve_discrete_lyapunov(a, bs @ bs.T)
    rows = np.zeros((3, size))
    for i in range(size):
        e, *_ = signals(np.eye(size)[i])
        rows[0, i] = e
    prev, u = n_el + n_f + n_p - 2, n_el + n_f + n_p - 1
    rows[1] = rows[0] / pilot.dt_s
    rows[1, prev] -= 1 / pilot.dt_s
    rows[2, u] = 1.0
    return covariance, rows


def optimal_control_model(
    element: ControlledElement,
    disturbance_std: float = 1.0,
    target_std: float = 0.0,
    delay_s: float = 0.2,
    neuromotor_lag_s: float = 0.1,
    observation_noise_db: float = -20.0,
    rate_noise_db: float | None = None,
    motor_noise_db: float = -25.0,
    error_rate_weight_s2: float = 0.0,
    forcing_model: tuple[tuple[float, ...], tuple[float, ...]] = FORCING_MODEL,
    noise: bool = True,
) -> OptimalControlPilot:
    """KBL's model for ``element`` at the element's time step, with the forcing the pilot has learnt
    (disturbance at the element input, target on the error; standard deviations in their units: the
    design depends on their shape and share only, their size sets the size of the noise, see the module
    doc).

    τ = ``delay_s`` (s), TN = ``neuromotor_lag_s`` (s), noise ratios in dB of the error, its rate (by
    default ``RATE_NOISE_DB`` of the element's class) and the control (REFERENCES.md: τ 0.15–0.2 s,
    TN 0.08–0.1 s, −20 dB and −25 dB), error-rate weight q_ė (s²), the forcing's shaping filter
    ``forcing_model`` (numerator, denominator coefficients in s, highest power first; stable and
    strictly proper). ValueError for a delay under one sample, no forcing, a negative weight or lag, a
    forcing model that is not a stable strictly proper filter, a loop that is unstable or noise levels
    with no fixed point."""
    dt = element.dt_s
    steps = delay_samples(delay_s, dt)
    if steps < 1:
        raise ValueError(f"optimal control model needs a delay of at least one sample, got {delay_s} s")
    if not neuromotor_lag_s > 0:
        raise ValueError(f"optimal control model needs a neuromotor lag > 0, got {neuromotor_lag_s} s")
    q_rate = error_rate_weight_s2
    if q_rate < 0:
        raise ValueError(f"optimal control model: error-rate weight must be ≥ 0, got {q_rate} s²")
    forcings = [s for s in (("disturbance", disturbance_std), ("target", target_std)) if s[1] > 0]
    if not forcings:
        raise ValueError("optimal control model needs a disturbance or target forcing with std > 0")
    reduced = element.dominant
    if reduced.A.shape[0] < element.continuous.A.shape[0]:
        element = from_lti(reduced, dt, element.name)
    truth = [_discrete_forcing(kind, std, forcing_model, dt) for kind, std in forcings]
    phi, gamma, noise_input, c_obs = _internal_model(element, truth)
    i_u = element.initial_state().size  # the pilot's control u follows the element's state

    def lqr(weight: float) -> np.ndarray:
        q = (np.outer(c_obs[0], c_obs[0]) + q_rate * np.outer(c_obs[1], c_obs[1])) * dt
        p = linalg.solve_discrete_are(phi, gamma[:, None], q, np.array([[weight * dt]]))
        return (gamma @ p @ phi) / (weight * dt + gamma @ p @ gamma)

    lo, hi = -10.0, 6.0  # log10 of the control-rate weight: smaller weight, faster control, smaller TN
    if not 1 / lqr(10**lo)[i_u] < neuromotor_lag_s < 1 / lqr(10**hi)[i_u]:
        raise ValueError(
            f"optimal control model: no control-rate weight in 1e{lo:g}–1e{hi:g} gives "
            f"TN = {neuromotor_lag_s} s"
        )
    for _ in range(60):
        mid = (lo + hi) / 2
        lo, hi = (lo, mid) if 1 / lqr(10**mid)[i_u] > neuromotor_lag_s else (mid, hi)
    rate_gain = lqr(10 ** ((lo + hi) / 2))
    lag = 1 / rate_gain[i_u]
    # u̇ = −l_u·u − l_x·z = (u_c − u)/TN: the lag acts on the actual u, the pilot commands u_c
    command_gain = rate_gain * lag
    command_gain[i_u] = 0.0
    phi = phi - np.outer(gamma, rate_gain[i_u] * np.eye(phi.shape[0])[i_u])
    gamma = gamma / lag
    motor_input = noise_input[:, -1] / lag
    powers = [np.linalg.matrix_power(phi, m) for m in range(steps + 1)]
    predictor = np.column_stack([powers[steps - 1 - i] @ gamma for i in range(steps)])
    if rate_noise_db is None:
        rate_noise_db = RATE_NOISE_DB[element.integrators]
    rho_y = 10 ** (np.array([observation_noise_db, rate_noise_db]) / 10)
    rho_u = 10 ** (motor_noise_db / 10)

    def design(variances: np.ndarray) -> OptimalControlPilot:
        v_obs = rho_y * np.pi * variances[:2]
        v_motor = rho_u * np.pi * variances[2]
        forcing_noise = noise_input[:, :-1]
        q = forcing_noise @ forcing_noise.T + np.outer(motor_input, motor_input) * v_motor / dt
        r = np.diag(v_obs / dt)
        p = linalg.solve_discrete_are(phi.T, c_obs.T, q, r)
        kalman = p @ c_obs.T @ np.linalg.inv(c_obs @ p @ c_obs.T + r)
        return OptimalControlPilot(
            dt, steps, phi, gamma, c_obs, kalman, command_gain @ powers[steps], command_gain @ predictor,
            np.sqrt(v_obs / dt), float(np.sqrt(v_motor / dt)), lag, noise,
            closed_loop_std=tuple(float(v) for v in np.sqrt(variances)),
        )  # fmt: skip

    forcing_var = sum(std**2 for _, std in forcings)
    variances = np.array([forcing_var, sum(f.rate_variance(dt) for f in truth), forcing_var])
    new = variances
    iteration = 0
    while iteration < NOISE_ITERATIONS:
        iteration += 1
        try:
            pilot = design(variances)
        except (np.linalg.LinAlgError, ValueError):  # the filter's Riccati equation: no (well-posed) solution
            break
        covariance, rows = _closed_loop_covariance(pilot, element, truth)
        new = np.maximum(np.einsum("ij,jk,ik->i", rows, covariance, rows), 1e-30 * forcing_var)
        if np.max(np.abs(new / variances - 1)) < NOISE_TOLERANCE:
            return design(new)
        if np.max(new) > 1e12 * forcing_var:
            break
        variances = new
    raise ValueError(
        f"optimal control model: the noise levels on {element.name} (e {observation_noise_db:g} dB, "
        f"ė {rate_noise_db:g} dB, u {motor_noise_db:g} dB) have no fixed point (closed-loop variances of "
        f"e, ė, u at {', '.join(f'{v:.3g}' for v in new)} after {iteration} iterations)"
    )
