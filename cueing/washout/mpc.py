"""Model-predictive cueing: linear MPC per channel with the platform's limits as hard constraints.

Each step, per channel (:mod:`cueing.washout.channels`: platform + vestibular error dynamics), a
condensed QP over ``horizon_steps`` blocks of ``block_s`` seconds (input held within a block) is solved:

    min Σ_k ê_k' Qe ê_k + z_p,k' Qp z_p,k + u_k' R u_k
    s.t. |position|, |velocity|, |angle| ≤ their limits at every block, |u| ≤ acceleration / rate limits,

assuming the aircraft input stays at its present value over the horizon. The first block's input is
applied for the step. The QP is solved with OSQP (``solver="osqp"``, the default: the Hessian and
constraint matrix are constant, so it is set up once per channel and only the gradient and bounds are
updated each step; ~20x faster than SLSQP here, see bench/bench_cueing.py) or with scipy's SLSQP
(``solver="slsqp"``), warm-started from the last plan shifted by one block. If the solver fails, the
shifted last plan is used (and counted). **Time budget:** with OSQP every channel's solve stops at its
share of ``solve_budget_s`` (OSQP's own ``time_limit``); a channel not solved by then flies its shifted
last plan too (counted in ``budget_overruns``), so a step's QPs never take much longer than the budget
(OSQP's setup-free update and the Python around it come on top: measured in bench/bench_cueing.py).
SLSQP has no time limit (the bench's baseline). The limits are per axis (a linear model cannot see the legs);
:class:`cueing.safety.SafetyStage` still guards the actuators.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import minimize

from cueing.washout.base import (
    GRAVITY_BODY_AT_REST_MPS2,
    ContinuousLTI,
    DiscreteCache,
    PoseCommand,
    check_inputs,
)
from cueing.washout.channels import Channel, PoseAssembler, standard_channels

Array = NDArray[np.float64]


def _vector(values: list[float]) -> Array:
    return np.asarray(values, dtype=float)


@dataclass(frozen=True)
class MpcParameters:
    """Horizon, weights and per-axis limits (pose order, SI); defaults ≈ 75 % of a Moog 6DOF2000E."""

    horizon_steps: int = 12
    block_s: float = 0.15
    perceived_force_weight: float = 1.0
    perceived_rate_weight: float = 100.0
    """Per (rad/s)² of perceived rotation error; 10× the optimal washout's: at 10 the MPC tilts at the
    platform's 20 deg/s rate limit to make sustained specific force, at 100 at ≈ 7 deg/s."""
    position_weight: float = 2.0
    velocity_weight: float = 0.5
    angle_weight: float = 0.5
    acceleration_weight: float = 0.02
    rate_weight: float = 0.2
    position_limit: Array = field(
        default_factory=lambda: _vector([0.18, 0.18, 0.13, *np.radians([15, 15, 15])])
    )
    """|position| (m) and |angle| (rad) limits."""
    rate_limit: Array = field(default_factory=lambda: _vector([0.35, 0.35, 0.22, *np.radians([20, 20, 30])]))
    """|velocity| (m/s) and |Euler rate| (rad/s) limits."""
    acceleration_limit_mps2: Array = field(default_factory=lambda: _vector([4.0, 4.0, 3.5]))
    solver_max_iterations: int = 50
    solver: str = "osqp"
    """"slsqp" (scipy) or "osqp" (needs the osqp package)."""
    solve_budget_s: float = 1e-3
    """Time budget of one step's QPs, all channels together, s (OSQP only; see the module docstring)."""

    def __post_init__(self) -> None:
        if self.solver not in SOLVERS:
            raise ValueError(
                f"MPC washout: field solver must be one of {', '.join(SOLVERS)}, not {self.solver!r}"
            )
        if not (isinstance(self.horizon_steps, int) and 1 <= self.horizon_steps <= 100):
            raise ValueError(
                f"MPC washout: field horizon_steps must be an integer in 1..100, not {self.horizon_steps!r}"
            )
        for name in ("position_limit", "rate_limit", "acceleration_limit_mps2"):
            value = np.asarray(getattr(self, name), dtype=float)
            size = 3 if name == "acceleration_limit_mps2" else 6
            if value.shape != (size,) or not np.all(value > 0.0):
                raise ValueError(f"MPC washout: field {name} must be {size} positive numbers")
            object.__setattr__(self, name, value)
        for name, value in self.__dict__.items():
            if isinstance(value, float) and not (np.isfinite(value) and value > 0.0):
                raise ValueError(f"MPC washout: field {name} must be a positive number, not {value!r}")


@dataclass(frozen=True)
class CondensedQP:
    """min ½ U'HU + g'U subject to lower ≤ G U ≤ upper and u_lower ≤ U ≤ u_upper."""

    H: Array
    g: Array
    G: Array
    lower: Array
    upper: Array
    u_lower: Array
    u_upper: Array


class SlsqpSolver:
    """scipy's SLSQP on a condensed QP, warm-started from the caller's plan."""

    def __init__(self, max_iterations: int) -> None:
        self.max_iterations = max_iterations

    def solve(self, qp: CondensedQP, start: Array) -> tuple[Array, str]:
        """The solution from ``start`` and ``"solved"`` or ``"failed"`` (SLSQP's success)."""
        G = np.vstack([qp.G, -qp.G])
        h = np.concatenate([qp.lower, -qp.upper])
        result = minimize(
            lambda U: 0.5 * U @ qp.H @ U + qp.g @ U,
            np.clip(start, qp.u_lower, qp.u_upper),
            jac=lambda U: qp.H @ U + qp.g,
            method="SLSQP",
            bounds=list(zip(qp.u_lower, qp.u_upper, strict=True)),
            constraints=[{"type": "ineq", "fun": lambda U: G @ U - h, "jac": lambda U: G}],
            options={"maxiter": self.max_iterations, "ftol": 1e-9},
        )
        return result.x, "solved" if result.success else "failed"


class OsqpSolver:
    """OSQP, set up on the first QP (constant H and G) and updated with g and the bounds after that."""

    def __init__(self, max_iterations: int, time_limit_s: float = 0.0) -> None:
        try:
            import osqp
        except ImportError:
            raise ValueError("MPC washout: solver 'osqp' needs the osqp package (pip install osqp)") from None
        self._osqp = osqp
        self.max_iterations = max_iterations
        self.time_limit_s = time_limit_s
        """Stop a solve after this long, s (0: no limit)."""
        self.problem = None

    def solve(self, qp: CondensedQP, start: Array) -> tuple[Array, str]:
        """The solution (warm-started from ``start``) and ``"solved"``, ``"over budget"`` (stopped at the
        time limit) or ``"failed"``."""
        from scipy import sparse

        lower = np.concatenate([qp.lower, qp.u_lower])
        upper = np.concatenate([qp.upper, qp.u_upper])
        if self.problem is None:
            self.problem = self._osqp.OSQP()
            A = sparse.csc_matrix(np.vstack([qp.G, np.eye(len(qp.g))]))
            self.problem.setup(
                P=sparse.csc_matrix(np.triu(qp.H)),
                q=qp.g,
                A=A,
                l=lower,
                u=upper,
                verbose=False,
                eps_abs=1e-6,
                eps_rel=1e-6,
                max_iter=40 * self.max_iterations,
                polishing=False,
                time_limit=self.time_limit_s,
            )
        else:
            self.problem.update(q=qp.g, l=lower, u=upper)
        self.problem.warm_start(x=start)
        result = self.problem.solve(raise_error=False)  # a failed solve falls back, it must not raise
        status = result.info.status
        return result.x, "solved" if status == "solved" else (
            "over budget" if "time limit" in status else "failed"
        )


SOLVERS = {"slsqp": SlsqpSolver, "osqp": OsqpSolver}


@dataclass(frozen=True)
class ChannelPredictor:
    """Prediction matrices of one channel: stacked z over the horizon = Sx z0 + Su U + Sw w."""

    channel: Channel
    plant: ContinuousLTI
    M: Array
    Mx: Array
    Mw: Array
    Gu: Array
    Gx: Array
    Gw: Array
    bound: Array
    u_bound: Array


def make_predictor(channel: Channel, params: MpcParameters) -> ChannelPredictor:
    """Condense the channel's cost and constraints over the horizon (done once, offline)."""
    n, m = channel.B.shape
    N = params.horizon_steps
    plant = ContinuousLTI(channel.A, np.hstack([channel.B, channel.E]), np.eye(n), np.zeros((n, 2 * m)))
    Ad, BEd = plant.discretise(params.block_s)
    Bd, Ed = BEd[:, :m], BEd[:, m:]
    Sx = np.zeros((N * n, n))
    Su = np.zeros((N * n, N * m))
    Sw = np.zeros((N * n, m))
    power = np.eye(n)
    for k in range(N):
        Sx[k * n : (k + 1) * n] = (power := Ad @ power)
        previous = Sw[(k - 1) * n : k * n] if k else np.zeros((n, m))
        Sw[k * n : (k + 1) * n] = Ad @ previous + Ed
        for j in range(k + 1):
            Su[k * n : (k + 1) * n, j * m : (j + 1) * m] = np.linalg.matrix_power(Ad, k - j) @ Bd
    translational = channel.translational_axis is not None
    error_w = np.sqrt(
        [
            params.perceived_force_weight if (i == 0 and translational) else params.perceived_rate_weight
            for i in range(m)
        ]
    )
    platform_w, limits, axes = [], [], []
    if channel.position_index is not None:
        a = channel.translational_axis
        platform_w += [params.position_weight, params.velocity_weight]
        limits += [params.position_limit[a], params.rate_limit[a]]
    if channel.angle_index is not None:
        a = channel.rotational_axis
        platform_w.append(params.angle_weight)
        limits.append(params.position_limit[a])
    for a in (channel.translational_axis, channel.rotational_axis):
        if a is not None:
            axes.append(params.acceleration_limit_mps2[a] if a < 3 else params.rate_limit[a])
    control_w = np.sqrt(
        [params.acceleration_weight if (i == 0 and translational) else params.rate_weight for i in range(m)]
    )
    # weighted outputs per block: perceived error (m), platform states (p), control (m)
    p = len(platform_w)
    Pz = np.zeros((p, n))
    Pz[np.arange(p), channel.platform_indices] = 1.0
    rows_z = np.vstack([error_w[:, None] * channel.Ce, np.sqrt(platform_w)[:, None] * Pz, np.zeros((m, n))])
    rows_u = np.vstack([error_w[:, None] * channel.De, np.zeros((p, m)), np.diag(control_w)])
    rows_w = np.vstack([error_w[:, None] * channel.Fe, np.zeros((p + m, m))])
    q = rows_z.shape[0]
    M = np.zeros((N * q, N * m))
    Mx = np.zeros((N * q, n))
    Mw = np.zeros((N * q, m))
    Gu = np.zeros((N * p, N * m))
    Gx = np.zeros((N * p, n))
    Gw = np.zeros((N * p, m))
    for k in range(N):
        zk = slice(k * n, (k + 1) * n)
        block = slice(k * q, (k + 1) * q)
        M[block] = rows_z @ Su[zk]
        M[block, k * m : (k + 1) * m] += rows_u
        Mx[block] = rows_z @ Sx[zk]
        Mw[block] = rows_z @ Sw[zk] + rows_w
        Gu[k * p : (k + 1) * p] = Pz @ Su[zk]
        Gx[k * p : (k + 1) * p] = Pz @ Sx[zk]
        Gw[k * p : (k + 1) * p] = Pz @ Sw[zk]
    return ChannelPredictor(
        channel, plant, M, Mx, Mw, Gu, Gx, Gw, np.tile(limits, N), np.tile(np.asarray(axes, dtype=float), N)
    )


@dataclass
class MpcState:
    """Per-channel states, last plans and plant discretisations; solver counters; the last QPs."""

    caches: list[DiscreteCache]
    z: list[Array]
    plans: list[Array]
    solvers: list[SlsqpSolver | OsqpSolver]
    euler_rate_radps: Array = field(default_factory=lambda: np.zeros(3))
    solver_failures: int = 0
    budget_overruns: int = 0
    """Channel solves stopped at their share of the time budget (their shifted plan flown instead)."""
    problems: list[CondensedQP] = field(default_factory=list)


class MpcWashout:
    """Linear model-predictive cueing (see the module docstring)."""

    name = "mpc"

    def __init__(self, params: MpcParameters | None = None) -> None:
        self.params = params or MpcParameters()
        self.predictors = [make_predictor(channel, self.params) for channel in standard_channels()]

    def _solver(self) -> SlsqpSolver | OsqpSolver:
        params = self.params
        if params.solver == "osqp":
            return OsqpSolver(params.solver_max_iterations, params.solve_budget_s / len(self.predictors))
        return SlsqpSolver(params.solver_max_iterations)

    def initial_state(self) -> MpcState:
        """At rest in neutral with a still pilot; plans of zeros."""
        return MpcState(
            [DiscreteCache(p.plant) for p in self.predictors],
            [np.zeros(p.channel.A.shape[0]) for p in self.predictors],
            [np.zeros(p.M.shape[1]) for p in self.predictors],
            [self._solver() for _ in self.predictors],
        )

    def quadratic_program(self, predictor: ChannelPredictor, z0: Array, w: Array) -> CondensedQP:
        """The channel's QP for the present state ``z0`` and aircraft input ``w``."""
        c = predictor.Mx @ z0 + predictor.Mw @ w
        offset = predictor.Gx @ z0 + predictor.Gw @ w
        return CondensedQP(
            H=2.0 * predictor.M.T @ predictor.M,
            g=2.0 * predictor.M.T @ c,
            G=predictor.Gu,
            lower=-predictor.bound - offset,
            upper=predictor.bound - offset,
            u_lower=-predictor.u_bound,
            u_upper=predictor.u_bound,
        )

    def step(
        self,
        state: MpcState,
        specific_force_head_body_mps2: ArrayLike,
        omega_head_body_radps: ArrayLike,
        dt_s: float,
    ) -> PoseCommand:
        """Solve every channel's QP and advance the platform by ``dt_s``; ``state`` is updated in place."""
        f, w = check_inputs(specific_force_head_body_mps2, omega_head_body_radps, dt_s)
        stimulus = np.concatenate([f - GRAVITY_BODY_AT_REST_MPS2, w])
        assembler = PoseAssembler()
        state.problems = []
        for k, predictor in enumerate(self.predictors):
            channel = predictor.channel
            m = channel.B.shape[1]
            inputs = stimulus[channel.axes]
            qp = self.quadratic_program(predictor, state.z[k], inputs)
            state.problems.append(qp)
            shifted = np.concatenate([state.plans[k][m:], state.plans[k][-m:]])
            plan, status = state.solvers[k].solve(qp, shifted)
            if not (status == "solved" and np.all(np.isfinite(plan))):
                if status == "over budget":
                    state.budget_overruns += 1
                else:
                    state.solver_failures += 1
                plan = np.clip(shifted, qp.u_lower, qp.u_upper)
            state.plans[k] = plan
            u = plan[:m]
            Ad, BEd = state.caches[k].at(dt_s)
            state.z[k] = Ad @ state.z[k] + BEd @ np.concatenate([u, inputs])
            assembler.add(channel, state.z[k], u)
        command = assembler.command(state.euler_rate_radps, dt_s)
        state.euler_rate_radps = command.euler_rate_radps
        return command
