"""Benchmark the compiled closed-loop simulator against python-control on the same model.

Scenario (issue 4): motorcycle default design, 100 km/h, asphalt_dry, 1 ms control, 0.1 ms
RK4 plant step, constant coil-current command from t = 0 (the closed loop python-control
can run too: ``input_output_response`` on :func:`mrabs_ctrl.iosys.make_plant`, same physics).

Prints, measured in this run:

- ``single_stop_s``: median wall time of ``--repeat`` single stops after warm-up [s];
- ``first_call_s``: a fresh process with a warm JIT cache, import + first stop [s];
- ``first_call_cold_s``: the same with an empty JIT cache (compilation included) [s];
- ``python_control_s``: ``control.input_output_response`` of the same stop with
  python-control's default solver settings [s] (``python_control_tight_s``: rtol 1e-8,
  1 ms maximum step, as in the cross-check test);
- ``ratio``: ``python_control_s / single_stop_s`` (``ratio_tight`` likewise);
- ``batch_stops_per_s``: throughput of ``simulate_batch`` over ``--batch`` stops.

Run from the repository root: ``python benchmarks/bench_simulate.py [--json]``.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

try:
    import mrabs_ctrl  # noqa: F401
except ModuleNotFoundError:  # running from a checkout without installing
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

import numpy as np

from mrabs_ctrl import load_design, make_controller, simulate, simulate_batch

SPEED = 100.0 / 3.6
ROAD = "asphalt_dry"
# a constant command that brakes hard without locking on dry asphalt: a third of the
# amplifier's limit (2 A of the old 6 A coil; 6.67 A of the shipped 20 A bridge)
CURRENT_FRACTION = 1.0 / 3.0  # [-]
CURRENT = CURRENT_FRACTION * load_design("motorcycle").brakes[0].mr.driver.i_max  # [A]

_FIRST_CALL = """
import time
t0 = time.perf_counter()
from mrabs_ctrl import load_design, make_controller, simulate
d = load_design("motorcycle")
simulate(d, make_controller("constant", d, current={current}), road="{road}", speed={speed},
         ramp_time=0.0)
print(time.perf_counter() - t0)
"""


def _first_call(cache_dir: str | None) -> float:
    """Wall time of import + first stop in a fresh interpreter [s]."""
    env = dict(os.environ)
    if cache_dir is not None:
        env["NUMBA_CACHE_DIR"] = cache_dir
    code = _FIRST_CALL.format(current=CURRENT, road=ROAD, speed=SPEED)
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", code], check=True, env=env, capture_output=True)
    return time.perf_counter() - t0


def _python_control(design, t_end: float, tight: bool) -> tuple[float, float]:
    """Time and stopping distance of the same stop through input_output_response.

    ``tight=False``: python-control's defaults (solve_ivp RK45, rtol 1e-3), what a user
    would run first; ``tight=True``: rtol 1e-8, atol 1e-9, max_step 1 ms (the settings of
    the cross-check test).
    """
    import control

    from mrabs_ctrl.iosys import make_plant

    sys_ = make_plant(design, ROAD)
    n = design.vehicle.n_wheels
    x0 = np.zeros(sys_.nstates)
    x0[0] = SPEED
    x0[2 : 2 + n] = SPEED / np.array([w.radius for w in design.vehicle.wheels])
    t = np.linspace(0.0, t_end, int(t_end / 1e-3) + 1)
    u = np.full((n, t.size), CURRENT)
    t0 = time.perf_counter()
    kwargs = {"max_step": 1e-3, "rtol": 1e-8, "atol": 1e-9} if tight else {}
    out = control.input_output_response(
        sys_, t, u, x0, solve_ivp_method="RK45", solve_ivp_kwargs=kwargs
    )
    elapsed = time.perf_counter() - t0
    v, s = out.states[0], out.states[1]
    below = np.flatnonzero(v < 0.1)
    if below.size == 0:  # not stopped by t_end: no distance to compare
        return elapsed, float("nan")
    return elapsed, float(s[below[0]])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print JSON only")
    ap.add_argument("--repeat", type=int, default=21, help="single stops to time (>= 20)")
    ap.add_argument("--batch", type=int, default=1000, help="stops in the batch run")
    args = ap.parse_args()

    design = load_design("motorcycle")
    ctrl = make_controller("constant", design, current=CURRENT)
    kw = {"road": ROAD, "speed": SPEED, "ramp_time": 0.0}  # command from t = 0, as below
    res = simulate(design, ctrl, **kw)  # warm-up (and JIT, if cold)
    times = []
    for _ in range(max(args.repeat, 20)):
        t0 = time.perf_counter()
        res = simulate(design, ctrl, **kw)
        times.append(time.perf_counter() - t0)
    single = statistics.median(times)

    with tempfile.TemporaryDirectory() as cache:
        cold = _first_call(cache)
        warm = _first_call(cache)

    t_end = res.metrics["stopping_time"] + 0.1
    pc_time, pc_distance = _python_control(design, t_end, tight=False)
    pc_tight, pc_tight_distance = _python_control(design, t_end, tight=True)

    rng = np.random.default_rng(0)
    scen = [{**kw, "speed": float(v)} for v in rng.uniform(25.0, 30.0, args.batch)]
    t0 = time.perf_counter()
    simulate_batch(design, ctrl, scen)
    batch_rate = args.batch / (time.perf_counter() - t0)

    out = {
        "single_stop_s": single,
        "first_call_s": warm,
        "first_call_cold_s": cold,
        "python_control_s": pc_time,
        "ratio": pc_time / single,
        "batch_stops_per_s": batch_rate,
        "python_control_tight_s": pc_tight,
        "ratio_tight": pc_tight / single,
        "stopping_distance_m": res.metrics["stopping_distance"],
        "python_control_distance_m": pc_distance,
        "python_control_tight_distance_m": pc_tight_distance,
        "plant_steps": int(round(res.metrics["stopping_time"] / 1e-4)),
        "cpu_count": os.cpu_count(),
    }
    if args.json:
        print(json.dumps(out, indent=2))
        return
    print(f"single stop (median of {len(times)}): {single * 1e3:8.2f} ms")
    print(f"  per plant step                   : {single / out['plant_steps'] * 1e9:8.0f} ns")
    print(f"first call, warm JIT cache          : {warm:8.2f} s")
    print(f"first call, cold (JIT compile)      : {cold:8.2f} s")
    print(f"python-control, default tolerances  : {pc_time:8.2f} s")
    print(f"ratio python-control / mrabs_ctrl   : {out['ratio']:8.0f} x")
    print(f"python-control, rtol 1e-8, 1 ms step: {pc_tight:8.2f} s")
    print(f"ratio (tight) / mrabs_ctrl          : {out['ratio_tight']:8.0f} x")
    print(f"batch throughput ({args.batch} stops)       : {batch_rate:8.0f} stops/s")
    print(
        f"stopping distance: mrabs {out['stopping_distance_m']:.3f} m, python-control "
        f"{pc_distance:.3f} m (default), {pc_tight_distance:.3f} m (tight)"
    )


if __name__ == "__main__":
    main()
