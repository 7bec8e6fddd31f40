"""Benchmark: scikit-fuzzy ``compute()`` versus the compiled lookup surface.

Times, per evaluation of the two-input Mamdani slip controller,

- scikit-fuzzy's ``ControlSystemSimulation.compute()`` on a scalar input (median over
  ``--n-skfuzzy`` distinct random points, input assignment included),
- bilinear lookup in the compiled surface (``surface_lookup``, 100,000 lookups inside an
  ``njit`` loop after warm-up),
- one call of the controller's cfunc kernel (through its C address from an ``njit`` loop, as the
  simulator calls it),

and the interpolation error of the surface at 1,000 seeded random points.

Run from the repository root::

    python benchmarks/bench_fuzzy.py [--json]
"""

from __future__ import annotations

import argparse
import ctypes
import json
import sys
import time
import warnings
from pathlib import Path

try:
    import mrabs_ctrl  # noqa: F401
except ImportError:  # not installed: use the source tree
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

import numba
import numpy as np

from mrabs_ctrl.controllers import fuzzy
from mrabs_ctrl.controllers.protocol import (
    M_ACTIVE,
    M_CURRENT,
    M_DEMAND,
    M_DT,
    M_SLIP,
    M_SLIP_REF,
    N_MEAS,
)

N_LOOKUPS = 100_000
N_KERNEL = 1_000_000
N_DEVIATION = 1_000
SEED = 2024


def time_skfuzzy(n: int, rng: np.random.Generator) -> float:
    """Median wall time of one scalar scikit-fuzzy ``compute()`` [s]."""
    from skfuzzy import control as ctrl

    sim = ctrl.ControlSystemSimulation(fuzzy.build_fuzzy_system())
    points = rng.uniform(-1.0, 1.0, (n + 1, 2))
    times = []
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", category=DeprecationWarning, module=r"skfuzzy(\.|$)")
        for k, (e, de) in enumerate(points):
            t0 = time.perf_counter()
            sim.input["e"] = float(e)
            sim.input["de"] = float(de)
            sim.compute()
            elapsed = time.perf_counter() - t0
            if k > 0:  # the first call builds skfuzzy's internal state
                times.append(elapsed)
    return float(np.median(times))


@numba.njit(cache=True)
def _lookup_loop(values, e, de):  # type: ignore[no-untyped-def]
    acc = 0.0
    for k in range(e.size):
        acc += fuzzy.surface_lookup(values, -1.0, 1.0, -1.0, 1.0, e[k], de[k])
    return acc


def time_surface(surface: fuzzy.FuzzySurface, rng: np.random.Generator) -> float:
    """Wall time of one bilinear lookup inside an njit loop [s] (best of 5 runs)."""
    e, de = rng.uniform(-1.0, 1.0, (2, N_LOOKUPS))
    _lookup_loop(surface.values, e[:10], de[:10])  # warm-up / compile
    best = np.inf
    for _ in range(5):
        t0 = time.perf_counter()
        _lookup_loop(surface.values, e, de)
        best = min(best, time.perf_counter() - t0)
    return best / N_LOOKUPS


_KERNEL_T = ctypes.CFUNCTYPE(
    ctypes.c_double,
    ctypes.POINTER(ctypes.c_double),
    ctypes.POINTER(ctypes.c_double),
    ctypes.POINTER(ctypes.c_double),
)
_kernel_ptr = _KERNEL_T(fuzzy.fuzzy_kernel.address)


@numba.njit
def _kernel_loop(g, s, m, n):  # type: ignore[no-untyped-def]
    acc = 0.0
    for k in range(n):
        m[M_SLIP] = 0.05 + 0.001 * (k % 100)  # slip swings around the reference
        acc += _kernel_ptr(g.ctypes, s.ctypes, m.ctypes)
    return acc


def time_kernel(surface: fuzzy.FuzzySurface) -> float:
    """Wall time of one cfunc-kernel call from compiled code [s] (best of 3 runs)."""
    ctl = fuzzy.fuzzy_controller(surface, ke=10.0, kde=0.01, ku=200.0)
    g = np.ascontiguousarray(ctl.gains[0])
    s = ctl.init()[0].copy()
    m = np.zeros(N_MEAS)
    m[M_DT], m[M_SLIP_REF], m[M_DEMAND], m[M_CURRENT], m[M_ACTIVE] = 1e-3, 0.1, 5.0, 2.0, 1.0
    _kernel_loop(g, s, m, 10)  # warm-up / compile
    best = np.inf
    for _ in range(3):
        t0 = time.perf_counter()
        _kernel_loop(g, s, m, N_KERNEL)
        best = min(best, time.perf_counter() - t0)
    return best / N_KERNEL


def max_deviation(surface: fuzzy.FuzzySurface, rng: np.random.Generator) -> float:
    """Max |surface - scikit-fuzzy| over seeded random points [-] (output range is 2)."""
    e, de = rng.uniform(-1.0, 1.0, (2, N_DEVIATION))
    return float(np.max(np.abs(surface(e, de) - fuzzy.evaluate_skfuzzy(e, de))))


def main(argv: list[str] | None = None) -> dict[str, float]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--n-skfuzzy", type=int, default=200, help="skfuzzy evaluations timed")
    args = parser.parse_args(argv)
    rng = np.random.default_rng(SEED)

    surface = fuzzy.compile_surface()
    result = {
        "skfuzzy_s": time_skfuzzy(max(args.n_skfuzzy, 1), rng),
        "surface_s": time_surface(surface, rng),
        "kernel_s": time_kernel(surface),
        "max_deviation": max_deviation(surface, rng),
        "compile_s": surface.compile_time,
        "n_grid": surface.shape[0],
    }
    result["ratio"] = result["skfuzzy_s"] / result["surface_s"]
    if args.json:
        print(json.dumps(result))
    else:
        n = surface.shape[0]
        print(f"surface grid            : {n} x {n}, compiled in {result['compile_s']:.2f} s")
        print(f"skfuzzy compute()       : {result['skfuzzy_s'] * 1e3:10.3f} ms / evaluation")
        print(f"surface lookup (njit)   : {result['surface_s'] * 1e9:10.1f} ns / evaluation")
        print(f"ratio                   : {result['ratio']:10.0f} x  (target >= 1000 x)")
        print(f"cfunc kernel            : {result['kernel_s'] * 1e9:10.1f} ns / call")
        print(
            f"max |surface - skfuzzy| : {result['max_deviation']:10.4f}"
            f"  ({100 * result['max_deviation'] / 2.0:.2f} % of the output range)"
        )
    return result


if __name__ == "__main__":
    main()
