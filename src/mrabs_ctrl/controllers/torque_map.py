"""The static MR field-torque map and its inverse, for controllers that command a torque.

The PID and sliding-mode controllers compute a brake-torque command ``T_cmd`` [N m] and turn it
into a coil-current command through the inverse of the static field-torque map
(``docs/model.md#mr-brake``) ::

    T_H(i) = K_H * tau_y(alpha * n_c * i),     i_cmd = T_H^{-1}(T_cmd)

with ``K_H = (2 pi N / 3)(r_o^3 - r_i^3)`` and the design's yield-stress law:

- Carlson, ``tau_y = tau_s tanh(c H)``: ``i = artanh(T / (K_H tau_s)) / (c alpha n_c)``;
- power law, ``tau_y = min(k H^beta, tau_max)``: ``i = (T / (K_H k))^(1/beta) / (alpha n_c)``,
  and the saturation onset for ``T >= K_H tau_max``.

Working in torque makes the loop gain independent of the operating current: the map's slope
``dT_H/di`` changes by a factor of two or more between a snowy and a dry road, and the inverse
cancels it, so one set of gains holds its crossover on every road (small signal,
``d i_cmd = dT_cmd / (dT_H/di)``). The forward map is the brake module's own kernel
(:func:`mrabs_ctrl.brake.mr_field_torque_kernel`, the one copy of the physics); it reads the
wheel's packed brake vector (:func:`mrabs_ctrl.brake.pack_brake`), which a controller stores in
its gains row (:func:`brake_row`).
"""

from __future__ import annotations

import numba as nb
import numpy as np

from ..brake import (
    N_BP,
    mr_current_of_torque,
    mr_field_torque_kernel,
    pack_brake,
)
from ..design.params import Design

__all__ = [
    "N_BP",
    "brake_row",
    "current_for_torque",
    "field_torque_at",
    "inverse_torque_kernel",
    "torque_kernel",
]

_ATANH_CAP = 1.0 - 1e-12  # fraction of the saturation torque beyond which i = I_max


def brake_row(design: Design, wheel: int) -> np.ndarray:
    """Packed MR brake vector of ``wheel`` (``BP_*`` layout, length ``N_BP``).

    Always the MR model: the controllers' command is a coil-current command, which the
    hydraulic comparison brake reads as the MR brake's static-equivalent torque
    (:func:`mrabs_ctrl.brake.pressure_command`), so the same inverse map serves both.
    """
    return pack_brake(design.brakes[wheel], "mr").copy()


@nb.njit(cache=True, inline="always", error_model="numpy")
def torque_kernel(bp: np.ndarray, current: float) -> float:
    """Field torque ``T_H(i)`` [N m] for a packed brake row ``bp`` (shape (1, N_BP))."""
    return mr_field_torque_kernel(bp, 0, current)


@nb.njit(cache=True, inline="always", error_model="numpy")
def inverse_torque_kernel(bp: np.ndarray, torque: float) -> float:
    """Coil current [A] whose static field torque is ``torque`` [N m], in ``[0, I_max]``.

    ``bp`` is a packed brake row of shape (1, N_BP). Torques at or above the saturation
    torque give ``I_max``; non-positive torques give 0; NaN gives NaN.
    """
    if not torque == torque:
        return torque
    return mr_current_of_torque(bp, 0, torque)


def _row2d(bp_row: np.ndarray) -> np.ndarray:
    row = np.ascontiguousarray(bp_row, dtype=np.float64).reshape(1, N_BP)
    return row


def field_torque_at(bp_row: np.ndarray, current: float) -> float:
    """Python view of :func:`torque_kernel`: ``T_H(i)`` [N m]."""
    return float(torque_kernel(_row2d(bp_row), float(current)))


def current_for_torque(bp_row: np.ndarray, torque: float) -> float:
    """Python view of :func:`inverse_torque_kernel`: ``T_H^{-1}(T)`` [A]."""
    return float(inverse_torque_kernel(_row2d(bp_row), float(torque)))
