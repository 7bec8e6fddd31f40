"""The two trivial controllers: ``none`` (no ABS) and ``constant`` (a fixed current).

``none`` passes the driver's demand straight to the brake (a panic stop without ABS locks
the wheel); ``constant`` commands a fixed coil current (still capped by the demand, as every
command is). Both are kernels of the controller protocol
(:mod:`mrabs_ctrl.controllers.protocol`).
"""

from __future__ import annotations

import numba as nb
import numpy as np

from ..design.params import Design
from ..errors import InputError
from .protocol import KERNEL_SIGNATURE, M_DEMAND, Controller

__all__ = ["constant_controller", "no_abs_controller"]


@nb.cfunc(KERNEL_SIGNATURE, cache=True)
def _none_kernel(g, s, m):
    return m[M_DEMAND]


@nb.cfunc(KERNEL_SIGNATURE, cache=True)
def _constant_kernel(g, s, m):
    return g[0]


def no_abs_controller(design: Design, road: object = None) -> Controller:
    """No ABS: the command equals the driver's demand at every sample."""
    n = design.vehicle.n_wheels
    # "abs": False tells the simulator there is no ABS ECU (no speed-estimator probe)
    return Controller("none", np.zeros((n, 1)), np.zeros((n, 1)), _none_kernel, {"abs": False})


def constant_controller(
    design: Design, current: float | None = None, road: object = None
) -> Controller:
    """A fixed coil-current command.

    Parameters
    ----------
    design : Design
        The design (sets the number of wheels and ``I_max``).
    current : float, optional
        Command [A] for every wheel, in ``[0, I_max]`` (default: half of each wheel's I_max).
    road : object
        Ignored (registry signature).
    """
    rows = []
    for wb in design.brakes:
        i_max = wb.mr.driver.i_max
        c = 0.5 * i_max if current is None else float(current)
        if not (0.0 <= c <= i_max):
            raise InputError(
                f"constant controller: current = {c} A is outside [0, I_max = {i_max} A]"
            )
        rows.append([c])
    g = np.array(rows)
    return Controller(
        "constant", g, np.zeros((len(rows), 1)), _constant_kernel, {"current": g[:, 0].tolist()}
    )
