"""Discrete-time single-input single-output linear systems at a fixed loop rate.

The one building block under the controlled elements and the linear parts of the pilot models: a
continuous transfer function or state-space model, discretised once (zero-order hold by default) at the
loop's time step, then stepped sample by sample. Frequency responses are available both for the
continuous system and for its discretisation (the latter is what a simulated run really contains).
A state model's minimal realisation (:func:`minimal_realisation`) drops the modes its input or output
never reach (an airframe's position and heading, under an attitude element); its dominant realisation
(:func:`dominant_realisation`) those too, and the ones its transfer function barely carries.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import linalg, signal


@dataclass(frozen=True)
class DiscreteLTI:
    """x[k+1] = a x[k] + b u[k],  y[k] = c x[k] + d u[k]; time step ``dt_s`` (s)."""

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    d: float
    dt_s: float

    @property
    def order(self) -> int:
        """Number of states."""
        return self.a.shape[0]

    def initial_state(self) -> np.ndarray:
        """The zero state (a fresh, writable array)."""
        return np.zeros(self.order)

    def output(self, x: np.ndarray, u: float) -> float:
        """y[k] for state x[k] and input u[k]."""
        return float(self.c @ x) + self.d * u if self.order else self.d * u

    def advance(self, x: np.ndarray, u: float) -> np.ndarray:
        """x[k+1] from x[k] and u[k] (a new array)."""
        return self.a @ x + self.b * u if self.order else x

    def frequency_response(self, omega_rad_s: np.ndarray) -> np.ndarray:
        """H(e^{jωdt}) of the discretised system at the angular frequencies ``omega_rad_s``."""
        z = np.exp(1j * np.asarray(omega_rad_s, dtype=float) * self.dt_s)
        if not self.order:
            return np.full(z.shape, self.d, dtype=complex)
        eye = np.eye(self.order)
        return np.array([self.c @ np.linalg.solve(zk * eye - self.a, self.b) + self.d for zk in z])


def as_state_space(system: signal.lti | signal.StateSpace | tuple) -> signal.StateSpace:
    """A continuous SISO state-space model from an ``lti``, a ``(num, den)`` or an ``(A, B, C, D)`` tuple."""
    if isinstance(system, tuple) and len(system) == 2 and not np.any(system[0]):  # a zero transfer function
        return signal.StateSpace(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.zeros((1, 1)))
    if isinstance(system, tuple):
        system = signal.lti(*system)
    ss = system.to_ss() if not isinstance(system, signal.StateSpace) else system
    if ss.A.shape == (1, 1) and not ss.B.any() and not ss.C.any():  # scipy's dummy state of a pure gain
        ss = signal.StateSpace(
            np.zeros((0, 0)), np.zeros((0, ss.B.shape[1])), np.zeros((ss.C.shape[0], 0)), ss.D
        )
    if ss.B.shape[1] != 1 or ss.C.shape[0] != 1:
        raise ValueError(
            f"expected a single-input single-output system, got {ss.B.shape[1]} inputs and "
            f"{ss.C.shape[0]} outputs"
        )
    return ss


def discretise(
    system: signal.lti | signal.StateSpace | tuple, dt_s: float, method: str = "zoh"
) -> DiscreteLTI:
    """Discretise a continuous SISO system at the time step ``dt_s`` (s) with ``method`` (scipy's names)."""
    if not dt_s > 0:
        raise ValueError(f"time step must be positive, got {dt_s} s")
    ss = as_state_space(system)
    if ss.A.shape[0] == 0:
        return DiscreteLTI(np.zeros((0, 0)), np.zeros(0), np.zeros(0), float(np.squeeze(ss.D)), dt_s)
    ad, bd, cd, dd, _ = signal.cont2discrete((ss.A, ss.B, ss.C, ss.D), dt_s, method=method)
    return DiscreteLTI(np.asarray(ad), np.asarray(bd)[:, 0], np.asarray(cd)[0], float(dd[0, 0]), dt_s)


def continuous_response(
    system: signal.lti | signal.StateSpace | tuple, omega_rad_s: np.ndarray
) -> np.ndarray:
    """H(jω) of a continuous SISO system (one batched solve of (jω I − A) x = B over the frequencies)."""
    ss = as_state_space(system)
    s = 1j * np.asarray(omega_rad_s, dtype=float)
    d = complex(np.squeeze(ss.D))
    n = ss.A.shape[0]
    if n == 0:
        return np.full(s.shape, d)
    flat = s.reshape(-1)
    x = np.linalg.solve(flat[:, None, None] * np.eye(n) - ss.A, np.broadcast_to(ss.B, (flat.size, n, 1)))
    return ((ss.C @ x)[:, 0, 0] + d).reshape(s.shape)


def pole_counts(poles: np.ndarray) -> tuple[int, int]:
    """(free integrators, right-half-plane poles) among ``poles`` (1/s); |p| below 1e-9 of the largest
    (or of 1) counts as an integrator."""
    poles = np.asarray(poles, dtype=complex)
    tiny = 1e-9 * max(float(np.max(np.abs(poles), initial=0.0)), 1.0)
    return int(np.sum(np.abs(poles) < tiny)), int(np.sum((poles.real > tiny) & (np.abs(poles) >= tiny)))


NEGLIGIBLE_MODE_SHARE = 1e-3
"""The largest share of |H(jω)| a group of modes' term may reach anywhere on the grid and still be left
out of a system's dominant realisation (:func:`dominant_realisation`): a loop closed on its output
neither sees nor moves such a mode (the C172's unstable spiral in its pitch attitude is the bank loop's
to hold, not the pitch loop's)."""
SAME_POLE = 1e-6
"""Poles closer than this (relative to their size where above 1) are one group (a repeated pole)."""


def _pole_groups(poles: np.ndarray) -> list[np.ndarray]:
    """The poles grouped: each group the poles within :data:`SAME_POLE` of one another (transitively),
    a complex pole with its conjugate."""

    def close(p: complex, q: complex) -> bool:
        return min(abs(p - q), abs(p - np.conj(q))) <= SAME_POLE * max(abs(p), 1.0)

    groups: list[list[int]] = []
    for i, p in enumerate(poles):
        near = [g for g in groups if any(close(p, poles[j]) for j in g)]
        groups = [g for g in groups if g not in near] + [[i, *(j for g in near for j in g)]]
    return [poles[g] for g in groups]


def _split(
    a: np.ndarray, b: np.ndarray, c: np.ndarray, kept: np.ndarray
) -> tuple[tuple[np.ndarray, ...], tuple[np.ndarray, ...]]:
    """(A, B, C) of the modes ``kept`` (poles of ``a``) and of the others, decoupled: the real Schur form
    ordered with the kept poles first, its off-diagonal block taken out by a Sylvester equation, so
    that the transfer function is the sum of the two parts' (the kept modes' invariant subspace and the
    others' spectral projection). ValueError where the ordering misplaces a pole."""

    def is_kept(re: float, im: float) -> bool:
        p = complex(re, im)
        return bool(np.any(np.abs(kept - p) <= SAME_POLE * max(abs(p), 1.0)))

    t, q, k = linalg.schur(a, output="real", sort=is_kept)
    if k != len(kept):
        raise ValueError(f"the real Schur form ordered {k} poles first, {len(kept)} were asked for")
    bz, cz = q.T @ b, c @ q
    t11, t12, t22 = t[:k, :k], t[:k, k:], t[k:, k:]
    x = linalg.solve_sylvester(t11, -t22, -t12)
    first = (t11, bz[:k] - x @ bz[k:], cz[:, :k])
    second = (t22, bz[k:], cz[:, :k] @ x + cz[:, k:])
    return first, second


def dominant_realisation(
    system: signal.StateSpace, omega_rad_s: np.ndarray, negligible: float = NEGLIGIBLE_MODE_SHARE
) -> signal.StateSpace:
    """``system`` (SISO, state space) without the groups of poles (:func:`_pole_groups`: a pole, a
    complex pair, a repeated pole) whose term in its transfer function stays below ``negligible`` of
    |H(jω)| everywhere on the grid ``omega_rad_s`` (rad/s): the modes its input or output never
    reaches (an airframe's position and heading under an attitude, whose term is 0) and those coupled
    too weakly to matter there (the C172's lateral modes in its pitch attitude, through its products of
    inertia; its unstable spiral at 40 m/s among them: a pitch loop neither sees nor moves it). Each
    group's term is its spectral projection's, from the system's own poles, so the poles kept are the
    system's; a Krylov minimal realisation (:func:`minimal_realisation`) instead captures a weakly
    reached mode in part near its tolerance, and its poles there are Ritz values, not the system's (the
    C172's pitch attitude at 50 m/s had one at +0.0002 1/s, the system's nearest 0, −0.0007 and
    −0.019)."""
    a, b, c, d = (np.asarray(m, dtype=float) for m in (system.A, system.B, system.C, system.D))
    if a.shape[0] == 0:
        return signal.StateSpace(a, b, c, d)
    w = np.asarray(omega_rad_s, dtype=float)
    magnitude = np.abs(continuous_response(system, w))
    magnitude = np.maximum(magnitude, 1e-12 * float(np.max(magnitude, initial=0.0)))
    groups = _pole_groups(np.linalg.eigvals(a))
    kept_groups = []
    for i, group in enumerate(groups):
        others = [g for j, g in enumerate(groups) if j != i]
        _, (ag, bg, cg) = _split(a, b, c, np.concatenate(others) if others else np.zeros(0, complex))
        term = continuous_response(signal.StateSpace(ag, bg, cg, np.zeros((1, 1))), w)
        if np.max(np.abs(term) / magnitude) >= negligible:
            kept_groups.append(group)
    if not kept_groups:
        return signal.StateSpace(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), d)
    (ak, bk, ck), _ = _split(a, b, c, np.concatenate(kept_groups))
    # a repeated pole is kept or dropped whole: its part the input or output never reaches goes here
    return _balanced(minimal_realisation(signal.StateSpace(ak, bk, ck, d)))


def _balanced(system: signal.StateSpace) -> signal.StateSpace:
    """``system`` with its states rescaled (same transfer function): A's rows and columns balanced
    (LAPACK's diagonal similarity), then input and output gains made equal in size. The Krylov bases
    leave the output's gain on one state and the input's spread (the C172's roll attitude: |C| 6964,
    |B| 2), and the optimal-control model's noise fixed point then wandered at 1e-4 instead of
    converging (200 iterations against 12)."""
    a, b, c, d = (np.asarray(m, dtype=float) for m in (system.A, system.B, system.C, system.D))
    if a.shape[0] == 0 or not (np.any(b) and np.any(c)):
        return system
    _, (scale, _) = linalg.matrix_balance(a, permute=False, separate=True)
    a, b, c = a / scale[:, None] * scale[None, :], b / scale[:, None], c * scale[None, :]
    gain = np.sqrt(np.linalg.norm(b) / np.linalg.norm(c))
    return signal.StateSpace(a, b / gain, c * gain, d)


def negative_real_axis_crossings(response: np.ndarray) -> np.ndarray:
    """Indices i of a frequency response sampled on an increasing grid where it crosses the negative real
    axis between samples i and i+1 (its phase passing ±180°): the phase crossovers of an open loop."""
    wrapped = np.angle(response)
    return np.nonzero((np.abs(np.diff(wrapped)) > np.pi) & (np.abs(wrapped[:-1]) > np.pi / 2))[0]


def closed_loop_unstable_poles(open_loop: np.ndarray, integrators: int, unstable_open: int) -> int:
    """Nyquist: right-half-plane poles of L/(1+L) from L(jω) on an increasing grid from ε (where the
    integrators dominate) to where |L| ≪ 1, delays included exactly: Z = P − (2Δ − kπ)/2π, Δ the change
    of arg(1+L) along the grid, P the open loop's unstable poles, k its integrators (the indentation
    around s = 0 turns arg L by −kπ)."""
    delta = float(np.diff(np.unwrap(np.angle(1 + open_loop))).sum())
    return round(unstable_open - (2 * delta - integrators * np.pi) / (2 * np.pi))


def _krylov_basis(a: np.ndarray, b: np.ndarray, tolerance: float) -> np.ndarray:
    """Orthonormal basis of span{b, A b, A² b, ...} (Arnoldi with reorthogonalisation): the subspace
    reachable from the input b. A new direction counts when its residual exceeds ``tolerance`` of |b|
    (the first) or of |A| (the others: A times a unit vector)."""
    n = a.shape[0]
    basis = np.zeros((n, 0))
    v = b.astype(float)
    scale = np.linalg.norm(v)
    for _ in range(n):
        for _ in range(2):
            v = v - basis @ (basis.T @ v)
        if scale == 0 or np.linalg.norm(v) <= tolerance * scale:
            break
        v = v / np.linalg.norm(v)
        basis = np.column_stack([basis, v])
        v = a @ v
        scale = np.linalg.norm(a)
    return basis


def minimal_realisation(system: signal.StateSpace, tolerance: float = 1e-9) -> signal.StateSpace:
    """The controllable and observable part of a SISO state-space model (same transfer function): the
    model projected on its reachable subspace, then on the observable subspace of that (Kalman
    decomposition by orthogonal Krylov bases; ``tolerance`` relative, after scaling each state so the
    rows of [A B] by their norms)."""
    a, b, c, d = (np.asarray(m, dtype=float) for m in (system.A, system.B, system.C, system.D))
    if a.shape[0] == 0:
        return signal.StateSpace(a, b, c, d)
    scale = np.linalg.norm(np.column_stack([a, b]), axis=1)
    scale = np.where(scale > 0, scale, 1.0)
    a, b, c = a / scale[:, None] * scale[None, :], b / scale[:, None], c * scale[None, :]
    q = _krylov_basis(a, b[:, 0], tolerance)
    a, b, c = q.T @ a @ q, q.T @ b, c @ q
    q = _krylov_basis(a.T, c[0], tolerance)
    return signal.StateSpace(q.T @ a @ q, q.T @ b, c @ q, d)
