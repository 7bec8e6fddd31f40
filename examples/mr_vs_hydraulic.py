# %% [markdown]
# # MR brake against hydraulic brake, and the baselines every controller must beat
#
# The source study's question (docs/model.md#mr-brake): does a magnetorheological brake make a
# better ABS
# actuator than a hydraulic one? We drive both brake models of the same design with the
# *same* controller: the hydraulic brake reads each current command as the pressure that
# makes the MR brake's static torque at that current, so the two stops differ only in the
# actuator dynamics — the coil as its magnetic circuit gives it (48 V H-bridge, 20 A; the
# solid steel's eddy currents make its small-signal lag ~0.16 s and its full-supply rise
# ~0.29 s) against the hydraulic lag (20 ms) plus its transport delay (10 ms).
#
# Then we put the continuous slip controllers next to two baselines: a MATLAB-style
# bang-bang on slip and a production-style rule-based cycle that sees only the wheel speed.
#
# Figures go to the folder in `MRABS_EXAMPLE_OUT` (default: a new temporary folder);
# `MRABS_EXAMPLE_SHORT=1` shortens the stops (15 m/s instead of 100 km/h).

# %%
import importlib.util
import os
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; remove to show figures interactively

from mrabs_ctrl import load_design
from mrabs_ctrl.compare import compare_brakes, compare_controllers
from mrabs_ctrl.plots.compare import (
    brake_comparison_figure,
    efficiency_bars_figure,
    slip_traces_figure,
)

OUT = Path(os.environ.get("MRABS_EXAMPLE_OUT") or tempfile.mkdtemp(prefix="mrabs_example_"))
OUT.mkdir(parents=True, exist_ok=True)
SHORT = os.environ.get("MRABS_EXAMPLE_SHORT") == "1"
speed = 15.0 if SHORT else 100 / 3.6  # initial speed [m/s]

# %% [markdown]
# ## The same controller on both brakes
#
# A quarter car (400 kg corner, MR brake of 1.50 kN m at 20 A) on wet asphalt. The slip
# reference is 0.9 times the road's peak slip (the simulator's default). We use the PID
# slip controller designed on the linear model at that operating point when it is
# available, else the bang-bang baseline.

# %%
design = load_design("quarter_car")
road = "asphalt_wet"
has_pid = importlib.util.find_spec("mrabs_ctrl.controllers.pid") is not None
name = "pid" if has_pid else "bang_bang"
cmp = compare_brakes(design, name, road=road, speed=speed)
print(cmp.to_text())

# %% [markdown]
# Reading the table: `t_peak` is when the slip is first caught at its reference — the first
# overshoot peak, or, where the slip creeps up to the reference without overshooting, the
# time it reaches it (the table's note says which). With the derived coil the MR brake is
# the slower actuator: its torque builds later, so its slip is caught later (the hydraulic
# brake, despite its transport delay, overshoots sooner and further). Efficiency = ideal /
# actual distance shows what that costs.

# %%
fig = brake_comparison_figure(cmp, t_max=1.5 if not SHORT else None)
fig.savefig(OUT / "mr_vs_hydraulic.png", dpi=110)

# %% [markdown]
# ## Baselines and the designed controllers on three roads
#
# `none` passes the driver's demand (the wheel locks), `bang_bang` switches between full
# demand and release on the sign of the slip error, `rule_based` runs the Bosch-style
# -a / +a / +A cycle on wheel deceleration alone (no slip, no body speed). The designed
# controllers (`pid`, `smc`, `fuzzy`) join the table where their modules are present.

# %%
names = ["none", "bang_bang", "rule_based"]
for extra, module in (("pid", "pid"), ("smc", "smc"), ("fuzzy", "fuzzy")):
    if importlib.util.find_spec(f"mrabs_ctrl.controllers.{module}") is not None:
        names.append(extra)
roads = ["asphalt_dry", "asphalt_wet", "snow"]
table = compare_controllers(design, names, roads=roads, speed=speed)
print(table.to_text())
print(table.to_text("stopping_distance", ".1f"))

# %%
fig = efficiency_bars_figure(table)
fig.savefig(OUT / "efficiency_bars.png", dpi=110)

# %% [markdown]
# ## What the slip does
#
# The bang-bang relay chatters around the reference through the coil's lag; the rule-based
# cycle swings wider, because it only learns that the wheel passed the friction peak from
# the wheel's deceleration and has to let it reaccelerate before building up again.

# %%
from mrabs_ctrl import make_controller, simulate

runs = {
    n: simulate(design, make_controller(n, design, road=road), road=road, speed=speed)
    for n in ("bang_bang", "rule_based")
}
fig = slip_traces_figure(runs, title=f"{design.name}, {road}", t_max=1.0 if not SHORT else None)
fig.savefig(OUT / "slip_traces.png", dpi=110)
for n, res in runs.items():
    m = res.metrics
    print(
        f"{n:>10}: efficiency {m['efficiency']:.3f}, slip RMS {m['slip_rms']:.3f}, "
        f"ABS cycles {m['abs_cycles']}"
    )
