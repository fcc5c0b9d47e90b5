"""Linear cueing channels with vestibular models: the plant of the optimal and the MPC washout.

Four decoupled channels, as in Sivan / Telban & Cardullo: longitudinal (surge + pitch, coupled by
tilt: platform f_x = a_x + g·θ), lateral (sway + roll: f_y = a_y − g·φ), heave and yaw. In each,

* the platform is a double integrator per translation (position, velocity; input acceleration) and an
  integrator per rotation (angle; input Euler rate, taken equal to the body rate: small angles);
* the vestibular models (:mod:`pilot_models.vestibular`) act on the *error* between the aircraft's
  and the platform's stimulus, so their outputs are the perceived error ê (linear models, so
  vest(aircraft) − vest(platform) = vest(aircraft − platform)).

State z = [otolith error (2), canal error (3), position, velocity, angle] (the parts the channel has),
control u = [acceleration, angular rate], exogenous aircraft input w = [specific-force deviation,
angular rate]: ż = A z + B u + E w, perceived error ê = Ce z + De u + Fe w.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import block_diag

from cueing.platform import GRAVITY_MPS2
from cueing.washout.base import PoseCommand
from pilot_models.vestibular import (
    CANALS,
    canal_transfer_function,
    otolith_transfer_function,
    state_space,
)

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Channel:
    """One cueing channel's linear model (see the module docstring).

    ``translational_axis`` / ``rotational_axis``: platform pose indices (0–2 translation, 3–5
    rotation) this channel drives, or None. ``position_index`` etc. locate platform states in z.
    """

    name: str
    translational_axis: int | None
    rotational_axis: int | None
    A: Array
    B: Array
    E: Array
    Ce: Array
    De: Array
    Fe: Array
    position_index: int | None
    angle_index: int | None

    @property
    def axes(self) -> list[int]:
        """The platform pose axes this channel drives (translation first), also its input order."""
        return [a for a in (self.translational_axis, self.rotational_axis) if a is not None]

    @property
    def platform_indices(self) -> list[int]:
        """Indices in z of the platform states (position, velocity, angle)."""
        out = [] if self.position_index is None else [self.position_index, self.position_index + 1]
        return out + ([] if self.angle_index is None else [self.angle_index])


def make_channel(name: str, translational_axis: int | None, rotational_axis: int | None) -> Channel:
    """Build a channel; the tilt coupling is +g for surge/pitch and −g for sway/roll."""
    blocks_A, blocks_in = [], []
    n_oto = n_can = 0
    if translational_axis is not None:
        Ao, Bo, Co, Do = state_space(*otolith_transfer_function())
        blocks_A.append(Ao)
        blocks_in.append((Bo, Co, Do))
        n_oto = Ao.shape[0]
    if rotational_axis is not None:
        Ac, Bc, Cc, Dc = state_space(*canal_transfer_function(CANALS[rotational_axis - 3]))
        blocks_A.append(Ac)
        blocks_in.append((Bc, Cc, Dc))
        n_can = Ac.shape[0]
    n_vest = n_oto + n_can
    n_trans = 2 if translational_axis is not None else 0
    n_rot = 1 if rotational_axis is not None else 0
    n = n_vest + n_trans + n_rot
    m = (translational_axis is not None) + (rotational_axis is not None)
    A = np.zeros((n, n))
    A[:n_vest, :n_vest] = block_diag(*blocks_A)
    B = np.zeros((n, m))
    E = np.zeros((n, m))
    Ce = np.zeros((m, n))
    De = np.zeros((m, m))
    Fe = np.zeros((m, m))
    # platform stimulus per input row: s_p = G_z z + G_u u (specific-force deviation, angular rate)
    G_z = np.zeros((m, n))
    G_u = np.eye(m)
    position_index = angle_index = None
    if translational_axis is not None:
        position_index = n_vest
        A[position_index, position_index + 1] = 1.0
        B[position_index + 1, 0] = 1.0
    if rotational_axis is not None:
        angle_index = n_vest + n_trans
        B[angle_index, m - 1] = 1.0
        if translational_axis is not None:
            G_z[0, angle_index] = {0: GRAVITY_MPS2, 1: -GRAVITY_MPS2}.get(translational_axis, 0.0)
    row = 0
    offset = 0
    for Bv, Cv, Dv in blocks_in:
        size = Bv.shape[0]
        sl = slice(offset, offset + size)
        # vestibular error dynamics driven by (aircraft − platform) stimulus of this row
        A[sl, :] -= Bv @ G_z[row : row + 1]
        B[sl, :] -= Bv @ G_u[row : row + 1]
        E[sl, row] = Bv[:, 0]
        Ce[row, sl] = Cv[0]
        Ce[row, :] -= Dv[0, 0] * G_z[row]
        De[row, :] -= Dv[0, 0] * G_u[row]
        Fe[row, row] = Dv[0, 0]
        offset += size
        row += 1
    return Channel(
        name, translational_axis, rotational_axis, A, B, E, Ce, De, Fe, position_index, angle_index
    )


class PoseAssembler:
    """Collects the channels' platform states and inputs of one step into a :class:`PoseCommand`."""

    def __init__(self) -> None:
        self.pose = np.zeros(6)
        self.rates = np.zeros(6)
        self.accelerations = np.zeros(3)

    def add(self, channel: Channel, z: Array, u: Array) -> None:
        """Take the channel's position, velocity and angle from its state z and acceleration/rate from u."""
        if channel.position_index is not None:
            axis = channel.translational_axis
            self.pose[axis] = z[channel.position_index]
            self.rates[axis] = z[channel.position_index + 1]
            self.accelerations[axis] = u[0]
        if channel.angle_index is not None:
            axis = channel.rotational_axis
            self.pose[axis] = z[channel.angle_index]
            self.rates[axis] = u[-1]

    def command(self, previous_euler_rate_radps: Array, dt_s: float) -> PoseCommand:
        """The pose command; Euler accelerations by differencing the rates over the step."""
        euler_acceleration = (self.rates[3:] - previous_euler_rate_radps) / dt_s
        pose, rates = self.pose, self.rates
        return PoseCommand(pose[:3], rates[:3], self.accelerations, pose[3:], rates[3:], euler_acceleration)


def standard_channels() -> tuple[Channel, ...]:
    """Longitudinal (surge x + pitch), lateral (sway y + roll), heave (z) and yaw channels."""
    return (
        make_channel("longitudinal", 0, 4),
        make_channel("lateral", 1, 3),
        make_channel("heave", 2, None),
        make_channel("yaw", None, 5),
    )
