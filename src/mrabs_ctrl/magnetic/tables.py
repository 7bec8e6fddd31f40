"""Flux-linkage tables of a brake coil: what a compiled simulator interpolates.

``psi(i) = n_c Phi(n_c i)`` on a uniform current grid, its inverse ``i(psi)`` on a uniform
flux-linkage grid, and the fluid field (and optionally the yield stress by the laws of
:mod:`mrabs_ctrl.brake`) along both, plus the scalar summaries of the coil: secant and
incremental inductance, stored energy and co-energy (docs/model.md#magnetic-circuit).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import quad
from scipy.optimize import brentq

from ..design.params import MRBrake
from ..yield_law import yield_stress_of_law
from .circuit import (
    MagneticCircuit,
    coil_flux_of_gap_flux,
    field_energy,
    flux_path,
    mmf_of_gap_flux,
    solve_flux,
)

__all__ = [
    "FluxTables",
    "coenergy_by_quadrature",
    "flux_linkage",
    "flux_tables",
    "incremental_inductance",
]


def flux_linkage(c: MagneticCircuit, turns: int, current: float | np.ndarray) -> np.ndarray:
    """Flux linkage ``psi = n_c Phi(n_c i)`` [Wb] at coil current ``i`` [A] (vectorised)."""
    return turns * solve_flux(c, turns * np.asarray(current, dtype=np.float64)).phi


def incremental_inductance(
    c: MagneticCircuit, turns: int, current: float, rel: float = 1e-5
) -> float:
    """Incremental inductance ``d psi / d i`` [H] at current ``i`` [A] (central difference)."""
    di = max(rel * abs(current), 1e-9)
    lo = max(current - di, 0.0) if current >= 0 else current - di
    hi = current + di
    psi = flux_linkage(c, turns, np.array([lo, hi]))
    return float((psi[1] - psi[0]) / (hi - lo))


@dataclass(frozen=True)
class FluxTables:
    """Tables of one coil on its circuit, from 0 to ``i_max``.

    Attributes
    ----------
    current : ndarray, shape (n,)
        Uniform current grid [A].
    flux_linkage : ndarray, shape (n,)
        ``psi(i)`` [Wb], strictly increasing.
    h_fluid, b_fluid : ndarray, shape (n,)
        Field strength [A/m] and flux density [T] in the fluid along ``current``.
    psi_grid : ndarray, shape (n,)
        Uniform flux-linkage grid from 0 to ``psi(i_max)`` [Wb].
    current_of_psi : ndarray, shape (n,)
        ``i(psi)`` [A] on ``psi_grid`` (exact inverse, not an interpolation).
    h_fluid_of_psi : ndarray, shape (n,)
        Fluid field [A/m] on ``psi_grid``.
    yield_stress, yield_stress_of_psi : ndarray, shape (n,) or None
        ``tau_y`` [Pa] along ``current`` and ``psi_grid`` (when a brake was given).
    inductance : float
        Secant ``psi(i_max) / i_max`` [H].
    inductance_incremental : float
        ``d psi / d i`` at ``i_max / 2`` [H].
    energy : float
        Stored field energy at ``i_max`` [J] (``∫ i d psi``).
    coenergy : float
        Co-energy at ``i_max`` ``i_max psi_max - energy`` [J] (``∫ psi d i``).
    turns : int
        ``n_c`` [-].
    """

    current: np.ndarray
    flux_linkage: np.ndarray
    h_fluid: np.ndarray
    b_fluid: np.ndarray
    psi_grid: np.ndarray
    current_of_psi: np.ndarray
    h_fluid_of_psi: np.ndarray
    yield_stress: np.ndarray | None
    yield_stress_of_psi: np.ndarray | None
    inductance: float
    inductance_incremental: float
    energy: float
    coenergy: float
    turns: int

    def current_at(self, psi: float | np.ndarray) -> np.ndarray:
        """``i(psi)`` [A] by linear interpolation of the inverse table."""
        return np.interp(psi, self.psi_grid, self.current_of_psi)

    def psi_at(self, current: float | np.ndarray) -> np.ndarray:
        """``psi(i)`` [Wb] by linear interpolation."""
        return np.interp(current, self.current, self.flux_linkage)


def flux_tables(
    c: MagneticCircuit, turns: int, i_max: float, n: int = 201, mr: MRBrake | None = None
) -> FluxTables:
    """Build the flux-linkage tables of a coil of ``turns`` on circuit ``c``.

    Parameters
    ----------
    c : MagneticCircuit
    turns : int
        ``n_c`` [-].
    i_max : float
        Top of the current grid [A].
    n : int
        Points per table (>= 3).
    mr : MRBrake, optional
        When given, ``tau_y(H_fluid)`` by :func:`mrabs_ctrl.yield_law.yield_stress_of_law`
        along both tables (the brake's own law).
    """
    if n < 3:
        raise ValueError(f"n = {n}: need at least 3 table points")
    if not (turns > 0 and i_max > 0):
        raise ValueError(f"turns = {turns}, i_max = {i_max} A: both must be > 0")
    path = flux_path(c)
    i = np.linspace(0.0, i_max, n)
    sol = solve_flux(c, turns * i)
    psi = turns * sol.phi
    psi_grid = np.linspace(0.0, psi[-1], n)
    # exact inverse: psi(Phi_gap) = n_c (Phi_gap + P_l F_pack) is explicit and increasing
    phi_g = np.zeros(n)
    for k in range(1, n - 1):
        lo, hi = np.searchsorted(psi, psi_grid[k]) - 1, np.searchsorted(psi, psi_grid[k])
        a, b = sol.phi_gap[max(lo, 0)], sol.phi_gap[min(hi, n - 1)]

        def g(x: float, target: float = psi_grid[k]) -> float:
            return turns * float(coil_flux_of_gap_flux(c, x, path)) - target

        phi_g[k] = a if a == b else brentq(g, a, b, xtol=1e-15 * b, rtol=4 * np.finfo(float).eps)
    phi_g[-1] = sol.phi_gap[-1]
    i_of_psi = mmf_of_gap_flux(c, phi_g, path) / turns
    i_of_psi[0], i_of_psi[-1] = 0.0, i_max
    h_of_psi = c.fluid.h(phi_g / c.gap_area)
    tau = tau_psi = None
    if mr is not None:
        tau, tau_psi = (
            yield_stress_of_law(mr.yield_stress, sol.h_fluid),
            yield_stress_of_law(mr.yield_stress, h_of_psi),
        )
    top = solve_flux(c, np.array([turns * i_max]))
    energy = float(field_energy(c, top)[0])
    psi_max = float(psi[-1])
    return FluxTables(
        current=i,
        flux_linkage=psi,
        h_fluid=sol.h_fluid,
        b_fluid=sol.b_fluid,
        psi_grid=psi_grid,
        current_of_psi=i_of_psi,
        h_fluid_of_psi=h_of_psi,
        yield_stress=tau,
        yield_stress_of_psi=tau_psi,
        inductance=psi_max / i_max,
        inductance_incremental=incremental_inductance(c, turns, 0.5 * i_max),
        energy=energy,
        coenergy=i_max * psi_max - energy,
        turns=turns,
    )


def coenergy_by_quadrature(c: MagneticCircuit, turns: int, i_max: float) -> float:
    """``∫_0^{i_max} psi(i) di`` [J] by adaptive quadrature (an independent check)."""
    val, _ = quad(
        lambda x: float(flux_linkage(c, turns, x)), 0.0, i_max, epsabs=0, epsrel=1e-11, limit=200
    )
    return float(val)
