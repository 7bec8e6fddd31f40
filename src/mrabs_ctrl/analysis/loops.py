"""The feedback loop: open loop ``L = C P``, closed loop, classical stability margins.

Sign convention: negative feedback of the slip, ``e = lam_ref - lam``, ``i_cmd = C(s) e``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control
import numpy as np

from ..linear.model import LinearSlipModel

LTI = control.StateSpace | control.TransferFunction


def _siso(sys: LinearSlipModel | LTI, output: int = 0, input: int = 0) -> LTI:
    """The SISO channel to analyse: a model's ``i_cmd -> slip`` or ``sys[output, input]``."""
    if isinstance(sys, LinearSlipModel):
        sys = sys.plant
    if not isinstance(sys, (control.StateSpace, control.TransferFunction)):
        raise TypeError(f"need a LinearSlipModel or an LTI system, got {type(sys).__name__}")
    if sys.issiso():
        return sys
    if not (0 <= output < sys.noutputs and 0 <= input < sys.ninputs):
        raise ValueError(
            f"output {output} / input {input} out of range: the system has "
            f"{sys.noutputs} outputs, {sys.ninputs} inputs"
        )
    return sys[output, input]


def loop(plant: LinearSlipModel | LTI, controller: LTI | float) -> LTI:
    """Open loop ``L = C P`` (``P``: the model's ``i_cmd -> slip``).

    Parameters
    ----------
    plant : LinearSlipModel or LTI
        Plant (a MIMO system: its first input and output).
    controller : LTI or float
        ``C(s)`` from slip error [-] to current command [A].

    Returns
    -------
    control.TransferFunction or control.StateSpace
    """
    p = _siso(plant)
    if isinstance(p, control.StateSpace):
        p = control.tf(p)
    L = controller * p
    L.name = f"L_{p.name}"
    return L


def closed_loop(plant: LinearSlipModel | LTI, controller: LTI | float) -> LTI:
    """Reference-to-slip closed loop ``T = L / (1 + L)``."""
    return control.feedback(loop(plant, controller), 1)


@dataclass(frozen=True)
class Margins:
    """Classical stability margins of a loop (``control.stability_margins``).

    Attributes
    ----------
    gm : float
        Gain margin, absolute [-] (inf: the phase never crosses -180°).
    gm_db : float
        Gain margin [dB].
    pm : float
        Phase margin [deg] (inf: the gain never crosses 1).
    sm : float
        Stability margin, the smallest distance of ``L(jw)`` to -1 [-].
    wcg : float
        Phase-crossover frequency, where ``gm`` is measured [rad/s] (MATLAB's ``Wcg``;
        python-control's ``wpc``). NaN when there is none.
    wcp : float
        Gain-crossover frequency, where ``pm`` is measured [rad/s] (MATLAB's ``Wcp``;
        python-control's ``wgc``).
    wms : float
        Frequency of ``sm`` [rad/s].
    open_loop_unstable : int
        Open-loop poles in the right half plane (past the friction peak: 1). With any, the
        classical margins alone do not decide stability: see ``closed_loop_stable``.
    closed_loop_stable : bool
        All poles of ``L / (1 + L)`` in the open left half plane.
    """

    gm: float
    gm_db: float
    pm: float
    sm: float
    wcg: float
    wcp: float
    wms: float
    open_loop_unstable: int
    closed_loop_stable: bool


def margins(loop_sys: LinearSlipModel | LTI) -> Margins:
    """Gain, phase and stability margins of an open loop (``control.stability_margins``).

    Parameters
    ----------
    loop_sys : LinearSlipModel or LTI
        Open loop ``L`` (a model: its ``i_cmd -> slip`` with ``C = 1``).

    Returns
    -------
    Margins
    """
    L = _siso(loop_sys)
    gm, pm, sm, wpc, wgc, wms = (float(x) for x in control.stability_margins(L))
    cl = control.feedback(L, 1).poles()
    return Margins(
        gm=gm,
        gm_db=20.0 * math.log10(gm) if gm > 0 and math.isfinite(gm) else math.inf,
        pm=pm,
        sm=sm,
        wcg=wpc,
        wcp=wgc,
        wms=wms,
        open_loop_unstable=int(np.sum(np.real(L.poles()) > 0.0)),
        closed_loop_stable=bool(np.all(np.real(cl) < 0.0)),
    )
