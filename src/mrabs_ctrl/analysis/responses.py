"""Responses of one channel: Bode, step, poles and zeros, Nyquist (python-control's own).

Frozen results that :mod:`mrabs_ctrl.plots.linear` draws.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Any

import control
import numpy as np

from ..linear.model import LinearSlipModel
from ..linear.transfer import clean_tf
from .loops import LTI, _siso


@dataclass(frozen=True, eq=False)
class BodeData:
    """Frequency response of one channel (``control.frequency_response``).

    Attributes
    ----------
    omega : ndarray, shape (n,)
        Frequencies [rad/s].
    magnitude : ndarray, shape (n,)
        ``|G(jw)|`` [output unit / input unit].
    magnitude_db : ndarray, shape (n,)
        ``20 log10 |G|`` [dB].
    phase_deg : ndarray, shape (n,)
        Unwrapped phase [deg].
    name, input, output : str
        System and signal names.
    response : control.FrequencyResponseData
        python-control's result (for ``control.bode_plot``).
    """

    omega: np.ndarray
    magnitude: np.ndarray
    magnitude_db: np.ndarray
    phase_deg: np.ndarray
    name: str
    input: str
    output: str
    response: Any


def bode(
    sys: LinearSlipModel | LTI,
    omega: np.ndarray | None = None,
    *,
    output: int = 0,
    input: int = 0,
) -> BodeData:
    """Bode data of a SISO channel.

    Parameters
    ----------
    sys : LinearSlipModel or LTI
        System (a model: ``i_cmd -> slip``; MIMO: ``sys[output, input]``).
    omega : ndarray, optional
        Frequencies [rad/s] (default: python-control's range around the poles and zeros).
    output, input : int
        Channel of a MIMO system.

    Returns
    -------
    BodeData
    """
    g = _siso(sys, output, input)
    r = control.frequency_response(
        g, None if omega is None else np.atleast_1d(np.asarray(omega, dtype=float))
    )
    w = np.asarray(r.omega, dtype=float)
    mag = np.abs(np.asarray(r.complex).reshape(-1))
    ph = np.degrees(np.unwrap(np.angle(np.asarray(r.complex).reshape(-1))))
    with np.errstate(divide="ignore"):
        db = 20.0 * np.log10(mag)
    return BodeData(w, mag, db, ph, g.name, g.input_labels[0], g.output_labels[0], r)


@dataclass(frozen=True, eq=False)
class StepData:
    """Step response of one channel (``control.step_response`` + ``control.step_info``).

    Attributes
    ----------
    time : ndarray, shape (n,)
        [s].
    output : ndarray, shape (n,)
        Output deviation for a step of ``amplitude`` [output unit].
    amplitude : float
        Input step [input unit].
    info : dict
        ``control.step_info`` (rise time [s], settling time [s], overshoot [%], peak, ...);
        meaningless for an unstable system.
    stable : bool
        All poles in the open left half plane.
    name, input, output_name : str
        System and signal names.
    """

    time: np.ndarray
    output: np.ndarray
    amplitude: float
    info: dict
    stable: bool
    name: str
    input: str
    output_name: str


def step(
    sys: LinearSlipModel | LTI,
    T: float | np.ndarray | None = None,
    *,
    amplitude: float = 1.0,
    output: int = 0,
    input: int = 0,
) -> StepData:
    """Step response of a SISO channel.

    Parameters
    ----------
    sys : LinearSlipModel or LTI
        System (a model: ``i_cmd -> slip``).
    T : float or ndarray, optional
        Final time [s] or time vector (default: python-control's choice).
    amplitude : float
        Step size [input unit] (the response is linear in it).
    output, input : int
        Channel of a MIMO system.

    Returns
    -------
    StepData
    """
    g = _siso(sys, output, input)
    r = control.step_response(g, T)
    t = np.asarray(r.time, dtype=float)
    y = amplitude * np.asarray(r.outputs, dtype=float).reshape(-1)
    stable = bool(np.all(np.real(g.poles()) < 0.0))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        info = dict(control.step_info(y, t)) if stable else {}
    return StepData(
        t, y, float(amplitude), info, stable, g.name, g.input_labels[0], g.output_labels[0]
    )


@dataclass(frozen=True, eq=False)
class PolesZeros:
    """Poles and zeros (``control.pole_zero_map``).

    Attributes
    ----------
    poles, zeros : ndarray of complex
        [1/s].
    stable : bool
        All poles in the open left half plane.
    name : str
        System name.
    """

    poles: np.ndarray
    zeros: np.ndarray
    stable: bool
    name: str


def poles_zeros(sys: LinearSlipModel | LTI) -> PolesZeros:
    """Poles and zeros of a system (a model: of its ``i_cmd -> slip`` channel).

    The poles are python-control's (``control.pole_zero_map``); the zeros are those of the
    transfer function without numerically infinite roots
    (:func:`mrabs_ctrl.linear.transfer.clean_tf`): a state-space conversion's round-off
    leading coefficient is not a zero of the model.
    """
    g = _siso(sys)
    pz = control.pole_zero_map(g)
    poles = np.asarray(pz.poles, dtype=complex)
    zeros = np.asarray(clean_tf(g).zeros(), dtype=complex)
    return PolesZeros(poles, zeros, bool(np.all(poles.real < 0.0)), g.name)


@dataclass(frozen=True, eq=False)
class NyquistData:
    """Nyquist analysis of an open loop (``control.nyquist_response``).

    Attributes
    ----------
    encirclements : int
        Clockwise encirclements ``N`` of -1.
    open_loop_unstable : int
        Right-half-plane open-loop poles ``P``.
    closed_loop_unstable : int
        ``Z = N + P``: right-half-plane closed-loop poles (Nyquist criterion).
    response : control.NyquistResponseData
        python-control's result (for ``control.nyquist_plot``).
    name : str
        System name.
    """

    encirclements: int
    open_loop_unstable: int
    closed_loop_unstable: int
    response: Any
    name: str


def nyquist(loop_sys: LinearSlipModel | LTI, omega: np.ndarray | None = None) -> NyquistData:
    """Nyquist criterion of an open loop ``L`` (``control.nyquist_response``)."""
    L = _siso(loop_sys)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = control.nyquist_response(L, omega)
    p = int(np.sum(np.real(L.poles()) > 0.0))
    return NyquistData(int(r.count), p, int(r.count) + p, r, L.name)
