"""The pieces of one pass of the compiled simulator loop (numba, inlined into ``run_stop``).

Each function is one job of :func:`mrabs_ctrl._simcore.run_stop`: pick the road in force,
take a control sample (measure, call the controller kernel, cap its command), record a row,
feed the actuators, advance the plant by one RK4 step, check the state and count encoder
edges (docs/model.md#sensing-and-timing, docs/model.md#numerics). All are
``inline="always"``: numba inlines them into the one compiled loop, so splitting the loop
costs nothing at run time and the arithmetic, and therefore every result, is unchanged.
Nothing here validates its input.
"""

from __future__ import annotations

import math

import numba as nb

from .brake import (
    BP_IMAX,
    BP_TYPE,
    HYDRAULIC,
    equivalent_current,
    field_current_kernel,
    pressure_command,
)
from .controllers.protocol import (
    M_ACTIVE,
    M_CURRENT,
    M_DEMAND,
    M_DT,
    M_FIRST,
    M_OMEGA,
    M_RADIUS,
    M_SLIP,
    M_SLIP_REF,
    M_T,
    M_UMAX,
    M_V,
    M_WDECEL,
    M_WHEEL,
)
from .vehicle.core import (
    AUX_FZ,
    AUX_FZRAW,
    AUX_LIFT,
    AUX_MU,
    AUX_SLIP,
    AUX_TB,
    WP_R,
    plant_rhs,
    slip_kernel,
)

__all__ = [
    "R_ACT",
    "R_ACTIVE",
    "R_BASE",
    "R_CMD",
    "R_FZ",
    "R_FZRAW",
    "R_LIFT",
    "R_MU",
    "R_OMEGA",
    "R_OMEGA_MEAS",
    "R_PER_WHEEL",
    "R_PITCH",
    "R_S",
    "R_SEG",
    "R_SLIP",
    "R_SLIPREF",
    "R_T",
    "R_TB",
    "R_V",
    "R_VEST",
    "actuator_inputs",
    "control_sample",
    "count_encoder_edges",
    "first_nonfinite",
    "ideal_speeds",
    "record_row",
    "rk4_step",
    "road_segment",
]

# --- recorded channels: one row per recorded sample ----------------------------------------------
R_T = 0  # time [s]
R_V = 1  # body speed [m/s]
R_S = 2  # distance [m]
R_LIFT = 3  # rear wheel lifted (1.0) [-]
R_ACTIVE = 4  # ABS active (1.0) [-]
R_FZRAW = 5  # rear load from the balance, before lift handling [N]
R_SEG = 6  # road segment in force
R_PITCH = 7  # pitch angle of the motorcycle body, rear up positive [rad] (0: quarter car)
R_VEST = 8  # body-speed signal of the controllers: the estimate, or the true speed (ideal) [m/s]
R_BASE = 9  # first per-wheel column; wheel w starts at R_BASE + w * R_PER_WHEEL
R_OMEGA = 0  # wheel speed [rad/s]
R_SLIP = 1  # slip [-]
R_CMD = 2  # command after the demand cap [A]
R_ACT = 3  # actuator: MR field-equivalent coil current [A] or pressure [Pa]
R_TB = 4  # brake torque [N m]
R_FZ = 5  # normal load [N]
R_MU = 6  # friction coefficient [-]
R_OMEGA_MEAS = 7  # measured wheel speed [rad/s]
R_SLIPREF = 8  # slip reference the controller saw [-]
R_PER_WHEEL = 9


@nb.njit(cache=True, inline="always", error_model="numpy")
def road_segment(seg, seg_at, seg_mode, x, t):
    """Road segment in force at state ``x``, time ``t``, searching on from ``seg``.

    ``seg_mode``: 0 no change, 1 position ``x[1] >= at``, 2 time ``t >= at``, 3 speed
    ``x[0] <= at``. Segments only advance.
    """
    n_seg = seg_at.size
    while seg + 1 < n_seg:
        nxt = seg_at[seg + 1]
        if (
            (seg_mode == 1 and x[1] >= nxt)
            or (seg_mode == 2 and t >= nxt)
            or (seg_mode == 3 and x[0] <= nxt)
        ):
            seg += 1
        else:
            break
    return seg


@nb.njit(cache=True, inline="always", error_model="numpy")
def _measured_speed(om_true, teeth, edge_last, edge_prev, t):
    """Wheel speed from an encoder of ``teeth`` teeth [rad/s] (``teeth == 0``: the true one).

    One tooth pitch over the last edge period, or over the time since the last edge when
    that is longer (a slowing wheel); the true speed until two edges are seen.
    """
    if teeth > 0.0 and edge_prev >= 0.0:
        return (2.0 * math.pi / teeth) / max(edge_last - edge_prev, t - edge_last)
    return om_true


@nb.njit(cache=True, inline="always", error_model="numpy")
def ideal_speeds(om_in, x, teeth, enc, t):
    """Wheel speeds of the ideal sensing into ``om_in`` [rad/s]: the true ones, or those of
    the plain encoder of ``teeth`` teeth (:func:`_measured_speed`)."""
    for w in range(om_in.size):
        om_in[w] = _measured_speed(x[2 + w], teeth, enc[1, w], enc[2, w], t)


@nb.njit(cache=True, inline="always", error_model="numpy")
def control_sample(
    kernel,
    gains,
    cstate,
    meas,
    cmd,
    om_meas_prev,
    om_old,
    t_base,
    om_in,
    v_sig,
    x,
    wp,
    bp,
    noise,
    use_noise,
    demand,
    ref,
    ref_step,
    t,
    t_ctrl,
    frac,
    v_eps,
    k,
    active,
    first,
):
    """One control sample: measure each wheel, call its controller, cap the command.

    The controller of wheel ``w`` sees the measurement vector ``meas`` (``M_*`` layout):
    the body-speed signal ``v_sig`` (the true speed, or the reference-speed estimate), the
    sensed wheel speed ``om_in[w]`` plus ``noise[k, w]`` when ``use_noise``, the slip and the
    wheel deceleration computed from them, the slip reference ``ref[w] + ref_step`` and the
    driver's demand ``demand[w] * frac``. Writes ``cmd`` (the held command, in ``[0, demand *
    frac]``; the driver's demand when ABS is inactive) and ``om_meas_prev`` (this sample's
    measured wheel speeds).

    Returns
    -------
    int
        ``-1``, or ``-2 - w`` when the controller of wheel ``w`` returned NaN or inf.
    """
    n = cmd.size
    bad = -1
    for w in range(n):
        radius = wp[w, WP_R]
        om = om_in[w]
        if use_noise:
            om = max(om + noise[k, w], 0.0)
        dem = demand[w] * frac
        meas[M_T] = t
        meas[M_DT] = t_ctrl
        meas[M_V] = v_sig
        meas[M_OMEGA] = om
        meas[M_RADIUS] = radius
        meas[M_SLIP] = slip_kernel(v_sig, om, radius, v_eps)
        meas[M_WDECEL] = -(om - om_old[w]) * radius / t_base if k > 0 else 0.0
        meas[M_SLIP_REF] = ref[w] + ref_step
        meas[M_DEMAND] = dem
        meas[M_UMAX] = bp[w, BP_IMAX]
        meas[M_CURRENT] = equivalent_current(bp, w, x[2 + n + w])
        meas[M_ACTIVE] = 1.0 if active else 0.0
        meas[M_FIRST] = 1.0 if first else 0.0
        meas[M_WHEEL] = w
        c = kernel(gains[w].ctypes, cstate[w].ctypes, meas.ctypes)
        if not math.isfinite(c):
            bad = -2 - w
        if not active:
            c = dem
        cmd[w] = min(max(c, 0.0), dem)
        om_meas_prev[w] = om
    return bad


@nb.njit(cache=True, inline="always", error_model="numpy")
def record_row(r, x, cmd, om_meas, aux, t, active, seg, bp, v_sig, ref, ref_step):
    """Write one recorded row ``r`` (``R_*`` layout); ``aux`` from the plant at ``x``,
    ``v_sig`` the controllers' body-speed signal, ``ref + ref_step`` their slip reference. The
    actuator column is the MR coil's field-equivalent current (its state may be the flux
    linkage) or the hydraulic pressure."""
    n = cmd.size
    r[R_T] = t
    r[R_V] = x[0]
    r[R_S] = x[1]
    r[R_LIFT] = aux[0, AUX_LIFT]
    r[R_ACTIVE] = 1.0 if active else 0.0
    r[R_FZRAW] = aux[0, AUX_FZRAW]
    r[R_SEG] = seg
    r[R_PITCH] = x[5 + 2 * n]
    r[R_VEST] = v_sig
    for w in range(n):
        b = R_BASE + w * R_PER_WHEEL
        r[b + R_OMEGA] = x[2 + w]
        r[b + R_SLIP] = aux[w, AUX_SLIP]
        r[b + R_CMD] = cmd[w]
        a = x[2 + n + w]
        r[b + R_ACT] = a if bp[w, BP_TYPE] == HYDRAULIC else field_current_kernel(bp, w, a)
        r[b + R_TB] = aux[w, AUX_TB]
        r[b + R_FZ] = aux[w, AUX_FZ]
        r[b + R_MU] = aux[w, AUX_MU]
        r[b + R_OMEGA_MEAS] = om_meas[w]
        r[b + R_SLIPREF] = ref[w] + ref_step


@nb.njit(cache=True, inline="always", error_model="numpy")
def actuator_inputs(u, cmd, bp, n_delay, dline, step):
    """Actuator inputs ``u`` from the held commands: the coil current command (MR), or the
    pressure command through a transport delay of ``n_delay[w]`` plant steps (hydraulic).

    ``dline[w]`` is a ring buffer written at slot ``step % n_delay[w]``; it reads zero for
    the first ``n_delay[w]`` steps.
    """
    for w in range(u.size):
        if bp[w, BP_TYPE] == HYDRAULIC:
            pc = pressure_command(bp, w, cmd[w])
            nd = n_delay[w]
            if nd == 0:
                u[w] = pc
            else:
                slot = step % nd
                u[w] = dline[w, slot]
                dline[w, slot] = pc
        else:
            u[w] = cmd[w]


@nb.njit(cache=True, inline="always", error_model="numpy")
def rk4_step(x, u, vp, wp, bp, model, rp, dt, k1, k4, xt, aux):
    """Advance ``x`` in place by one classical RK4 step ``dt`` with the input held at ``u``.

    Written as a stage loop so that the plant is inlined at one call site (one inlined copy
    keeps compile time short and lets LLVM drop reference counting). ``k1``, ``xt`` are
    scratch; ``k4`` must be zero on entry and is zero again on return.
    """
    ns = x.size
    for st in range(4):
        if st == 0:
            for j in range(ns):
                xt[j] = x[j]
        else:
            c = dt if st == 3 else 0.5 * dt
            for j in range(ns):
                xt[j] = x[j] + c * k1[j]
        plant_rhs(xt, u, vp, wp, bp, model, rp, k1, aux)
        wgt = dt / 6.0 if (st == 0 or st == 3) else dt / 3.0
        for j in range(ns):
            k4[j] += wgt * k1[j]
    for j in range(ns):
        x[j] += k4[j]
        k4[j] = 0.0


@nb.njit(cache=True, inline="always", error_model="numpy")
def first_nonfinite(x):
    """Index of the first NaN or inf entry of ``x``, or -1."""
    for j in range(x.size):
        if not math.isfinite(x[j]):
            return j
    return -1


@nb.njit(cache=True, inline="always", error_model="numpy")
def count_encoder_edges(enc, om0, x, t, dt, teeth):
    """Advance each wheel's encoder angle over the last step and time-stamp a new edge.

    ``enc`` rows: angle [teeth], time of the last edge, time of the edge before [s] (-1:
    none yet). The angle grows by the trapezoidal integral of the wheel speed from ``om0``
    (step start) to ``x`` (step end); an edge's time is interpolated linearly in the step.
    """
    for w in range(om0.size):
        a0 = enc[0, w]
        a1 = a0 + 0.5 * (om0[w] + x[2 + w]) * dt * teeth / (2.0 * math.pi)
        if math.floor(a1) > math.floor(a0):
            te = t - dt + dt * (math.floor(a1) - a0) / (a1 - a0)
            enc[2, w] = enc[1, w]
            enc[1, w] = te
        enc[0, w] = a1
