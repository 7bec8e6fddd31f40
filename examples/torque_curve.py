# %% [markdown]
# # The MR brake's torque–current curve and the lock margin
#
# The first output of the toolbox (docs/model.md#mr-brake): how much brake torque the
# magnetorheological
# brake makes at each coil current, and whether that is enough to lock the wheel at peak
# friction on dry asphalt. If it is not, no controller can reach the friction peak and the
# ABS is torque-limited; if it is far more, the current resolution near the peak matters.
#
# Figures go to the folder in `MRABS_EXAMPLE_OUT` (default: a new temporary folder).

# %%
import math
import os
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; remove to show figures interactively

from mrabs_ctrl import ROADS, load_design
from mrabs_ctrl.brake import torque_curve, viscous_coefficient
from mrabs_ctrl.design import G
from mrabs_ctrl.plots.brake import torque_curve_figure
from mrabs_ctrl.vehicle import loads, rear_lift_deceleration

OUT = Path(os.environ.get("MRABS_EXAMPLE_OUT") or tempfile.mkdtemp(prefix="mrabs_example_"))
OUT.mkdir(parents=True, exist_ok=True)
SHORT = os.environ.get("MRABS_EXAMPLE_SHORT") == "1"  # fewer points in the test suite

# %% [markdown]
# ## The design
#
# The packaged motorcycle: 250 kg bike + rider, a multi-disc MR brake on each wheel
# (front 8 fluid faces between r_i = 50 mm and r_o = 110 mm, MRF-132DG, Carlson yield law).

# %%
design = load_design("motorcycle")
print(f"{design.name}: {design.vehicle.mass:.0f} kg, wheels {design.vehicle.wheel_names}")

# %% [markdown]
# ## Torque against current
#
# `T_b(i) = T_H(i) + T_mu(omega)`: the field (yield) torque follows the fluid's yield stress
# at the field the magnetic circuit gives (docs/model.md#magnetic-circuit). Both saturate:
# the field through the B-H curves of the fluid and the steel, the yield stress through
# Carlson's tanh law. The viscous drag is there even at zero current.
# We take the wheel speed of 100 km/h for the drag.

# %%
speed = 100 / 3.6  # [m/s]
n_points = 7 if SHORT else 25
curves = {}
for name, wheel, wb in zip(
    design.vehicle.wheel_names, design.vehicle.wheels, design.brakes, strict=True
):
    omega = speed / wheel.radius  # [rad/s]
    curves[name] = torque_curve(wb.mr, omega=omega, n=n_points)
    c = curves[name]
    print(
        f"\n{name} wheel, omega = {omega:.1f} rad/s "
        f"(drag coefficient {viscous_coefficient(wb.mr):.3f} N m s)"
    )
    print(f"{'i [A]':>8}{'T_H [N m]':>12}{'T_mu [N m]':>12}{'T_b [N m]':>12}")
    for i, th, tv, tb in zip(c.current, c.field_torque, c.viscous_torque, c.torque, strict=True):
        print(f"{i:8.2f}{th:12.1f}{tv:12.1f}{tb:12.1f}")

# %% [markdown]
# The slope `dT_b/di` is the actuator gain the slip controllers see: it falls several-fold
# from 0 to I_max as the fluid and the steel of the magnetic circuit saturate (their B-H
# curves), so a linear design at low current is far too aggressive near full torque.

# %%
for name, c in curves.items():
    gain_0 = (c.torque[1] - c.torque[0]) / (c.current[1] - c.current[0])
    gain_max = (c.torque[-1] - c.torque[-2]) / (c.current[-1] - c.current[-2])
    print(f"{name}: dT/di = {gain_0:.0f} N m/A near 0 A, {gain_max:.0f} N m/A near I_max")

# %% [markdown]
# ## Lock margin
#
# Locking a wheel at peak friction needs `R mu* Fz`. Braking moves load forwards: the front
# wheel carries the most when the bike decelerates as hard as it can before the rear lifts,
# `d = g min(mu*, a/h)`; the rear wheel carries the most at rest (its static load).
# Margin = maximum field torque / lock torque; above 1 the brake can lock the wheel.

# %%
road = ROADS["asphalt_dry"]
d_lock = min(G * road.peak_mu, rear_lift_deceleration(design))
fz = {"front": loads(design, d_lock).front, "rear": loads(design, 0.0).rear}
lock = {}
for name, wheel in zip(design.vehicle.wheel_names, design.vehicle.wheels, strict=True):
    lock[name] = wheel.radius * road.peak_mu * fz[name]
    t_max = curves[name].field_torque[-1]
    print(
        f"{name}: max {t_max:.0f} N m, lock {lock[name]:.0f} N m at Fz = {fz[name]:.0f} N, "
        f"margin {t_max / lock[name]:.2f}"
    )
print(
    f"(front load taken at d = {d_lock:.2f} m/s^2 = {d_lock / G:.3f} g; rear lifts at "
    f"{rear_lift_deceleration(design) / G:.3f} g)"
)
assert all(curves[n].field_torque[-1] > lock[n] for n in lock), "a brake cannot lock its wheel"
assert math.isclose(fz["front"], design.vehicle.mass * G, rel_tol=1e-9)  # lift-limited

# %% [markdown]
# ## Figure
#
# Both wheels on one set of axes, with the lock torques as dash-dot lines: the current at
# which a curve crosses its lock line is where the wheel starts to lock on dry asphalt.

# %%
fig = torque_curve_figure(
    curves, title="Motorcycle MR brakes at 100 km/h, dry-asphalt lock torques", lock_torque=lock
)
path = OUT / "torque_curve.png"
fig.savefig(path, dpi=110)
print(f"figure written to {path}")
