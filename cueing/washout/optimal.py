"""Optimal washout (Sivan; Telban & Cardullo): LQ-designed filters with the vestibular models in the cost.

Per channel (:mod:`cueing.washout.channels`), offline: the aircraft input w is modelled as first-order
filtered white noise (ẇ = −ω_w w + noise), appended to the state, and the infinite-horizon LQ problem

    min ∫ ê' Qe ê + z_p' Qp z_p + u' R u dt      (ê perceived error, z_p platform states, u platform input)

is solved with scipy's continuous algebraic Riccati solver. The resulting state feedback
u = −K_z z − K_w w is a linear washout filter from the aircraft input to the platform motion; online it
is one discretised (zero-order hold) linear system per channel.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import solve_continuous_are

from cueing.washout.base import (
    GRAVITY_BODY_AT_REST_MPS2,
    ContinuousLTI,
    DiscreteCache,
    PoseCommand,
    check_inputs,
)
from cueing.washout.channels import Channel, PoseAssembler, standard_channels

Array = NDArray[np.float64]


@dataclass(frozen=True)
class OptimalParameters:
    """LQ weights (same in every channel) and the design bandwidth of the aircraft input, SI units.

    The defaults are tuned (``flightloop cueing tune --algorithm optimal --budget 100``, Moog preset,
    60 Hz, the standard manoeuvre set): perceived-error cost 5.003 threshold units against 5.380 for
    the first hand-set weights (1, 10, 6, 2, 1, 0.05, 0.5, 1.0 in field order), take-off roll 1.685
    (3.024), pitch doublet 8.576 (8.592), coordinated turn 5.495 (5.554), turbulence 4.260 (4.351).
    A slow input model (0.11 rad/s) and light velocity and angle weights let the sustained surge be
    cued by tilt for longer.
    """

    perceived_force_weight: float = 0.9
    """Qe on perceived specific-force error, per (m/s²)²."""
    perceived_rate_weight: float = 16.0
    """Qe on perceived angular-rate error, per (rad/s)²."""
    position_weight: float = 8.6
    velocity_weight: float = 0.1
    angle_weight: float = 0.1
    acceleration_weight: float = 0.018
    rate_weight: float = 4.2
    input_bandwidth_radps: float = 0.11

    def __post_init__(self) -> None:
        for name, value in self.__dict__.items():
            if not (np.isfinite(value) and value > 0.0):
                raise ValueError(f"optimal washout: field {name} must be a positive number, not {value!r}")


@dataclass(frozen=True)
class ChannelFilter:
    """One channel's closed-loop washout: ż = Acl z + Bcl w, u = −Kz z − Kw w."""

    channel: Channel
    system: ContinuousLTI
    Kz: Array
    Kw: Array


def design_channel(channel: Channel, params: OptimalParameters) -> ChannelFilter:
    """Solve the channel's LQ problem (Riccati) and return its washout filter."""
    n, m = channel.B.shape
    Aa = np.block([[channel.A, channel.E], [np.zeros((m, n)), -params.input_bandwidth_radps * np.eye(m)]])
    Ba = np.vstack([channel.B, np.zeros((m, m))])
    error_weight = np.array(
        [
            params.perceived_force_weight
            if (i == 0 and channel.translational_axis is not None)
            else params.perceived_rate_weight
            for i in range(m)
        ]
    )
    sqrt_e = np.sqrt(error_weight)[:, None]
    platform_weight = []
    if channel.position_index is not None:
        platform_weight += [params.position_weight, params.velocity_weight]
    if channel.angle_index is not None:
        platform_weight.append(params.angle_weight)
    P = np.zeros((len(platform_weight), n + m))
    P[np.arange(len(platform_weight)), channel.platform_indices] = np.sqrt(platform_weight)
    Cz = np.vstack([sqrt_e * np.hstack([channel.Ce, channel.Fe]), P])
    Dz = np.vstack([sqrt_e * channel.De, np.zeros((len(platform_weight), m))])
    control_weight = np.diag(
        [
            params.acceleration_weight
            if (i == 0 and channel.translational_axis is not None)
            else params.rate_weight
            for i in range(m)
        ]
    )
    Q, N, R = Cz.T @ Cz, Cz.T @ Dz, Dz.T @ Dz + control_weight
    X = solve_continuous_are(Aa, Ba, Q, R, s=N)
    K = np.linalg.solve(R, Ba.T @ X + N.T)
    Kz, Kw = K[:, :n], K[:, n:]
    Acl = channel.A - channel.B @ Kz
    Bcl = channel.E - channel.B @ Kw
    if np.max(np.linalg.eigvals(Acl).real) >= 0.0:
        raise ValueError(
            f"optimal washout: the {channel.name} channel's LQ design is not stable; check the weights"
        )
    return ChannelFilter(channel, ContinuousLTI(Acl, Bcl, -Kz, -Kw), Kz, Kw)


@dataclass
class OptimalState:
    """Per-channel filter states and discretisations, and the last Euler rates."""

    caches: list[DiscreteCache]
    z: list[Array]
    euler_rate_radps: Array = field(default_factory=lambda: np.zeros(3))


class OptimalWashout:
    """Optimal (LQ) washout; the Riccati design runs once, in the constructor."""

    name = "optimal"

    def __init__(self, params: OptimalParameters | None = None) -> None:
        self.params = params or OptimalParameters()
        self.filters = [design_channel(channel, self.params) for channel in standard_channels()]

    def initial_state(self) -> OptimalState:
        """At rest in neutral with a still pilot (zero perceived error)."""
        return OptimalState(
            [DiscreteCache(f.system) for f in self.filters],
            [np.zeros(f.system.A.shape[0]) for f in self.filters],
        )

    def step(
        self,
        state: OptimalState,
        specific_force_head_body_mps2: ArrayLike,
        omega_head_body_radps: ArrayLike,
        dt_s: float,
    ) -> PoseCommand:
        """One step of every channel's washout filter; ``state`` is advanced in place."""
        f, w = check_inputs(specific_force_head_body_mps2, omega_head_body_radps, dt_s)
        stimulus = np.concatenate([f - GRAVITY_BODY_AT_REST_MPS2, w])
        assembler = PoseAssembler()
        for k, filt in enumerate(self.filters):
            channel = filt.channel
            inputs = stimulus[channel.axes]
            Ad, Bd = state.caches[k].at(dt_s)
            state.z[k] = Ad @ state.z[k] + Bd @ inputs
            u = filt.system.C @ state.z[k] + filt.system.D @ inputs
            assembler.add(channel, state.z[k], u)
        command = assembler.command(state.euler_rate_radps, dt_s)
        state.euler_rate_radps = command.euler_rate_radps
        return command
