"""Compiled core of the sampled-data closed-loop simulator (numba, cached on disk).

The plant (:func:`mrabs_ctrl.vehicle.core.plant_rhs`) is integrated with classical RK4 at a
fixed step ``dt``; every ``n_sub`` steps the controller kernel runs once per wheel and its
command is held (zero-order hold) until the next sample. Roads change between plant steps.
:func:`run_stop` is the loop; its steps are the inlined kernels of :mod:`mrabs_ctrl._simsteps`.
Public entry: :func:`mrabs_ctrl.simulate.simulate`; nothing here validates its input.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
from numba import types
from numba.extending import intrinsic

from ._simsteps import (
    actuator_inputs,
    control_sample,
    count_encoder_edges,
    first_nonfinite,
    ideal_speeds,
    record_row,
    rk4_step,
    road_segment,
)
from .brake import BP_HDELAY, BP_TYPE, HYDRAULIC, field_current_kernel
from .controllers.protocol import N_MEAS
from .pitchguard import P_COMBINED, P_PROTECT, guard_caps
from .sensing import (
    N_ENC,
    N_EST,
    S_MODE,
    encoder_init,
    encoder_step,
    estimator_init,
    probe_release,
    sense,
)
from .slipref import slipref_update
from .slipref_fit import N_SR, P_MODE, slipref_init
from .vehicle.core import (
    AUX_FZ,
    N_AUX_PER_WHEEL,
    VP_NW,
    VP_THPO,
    VP_VEPS,
    WP_J,
    WP_R,
    land,
    plant_rhs,
)

# --- options vector ------------------------------------------------------------------------------
O_DT = 0  # plant step [s]
O_NSUB = 1  # plant steps per control sample
O_TMAX = 2  # time limit [s]
O_VSTOP = 3  # end of the stop [m/s]
O_VCUT = 4  # ABS cut-off speed [m/s]
O_RAMP = 5  # driver demand ramp time [s]
O_TEETH = 6  # encoder teeth per revolution of the ideal sensing (0: true wheel speed)
O_NOISE = 7  # 1.0: add noise[k, w] to the measured wheel speed
O_REC = 8  # record every O_REC control samples
O_SEGMODE = 9  # road switching: 0 none, 1 position [m], 2 time [s], 3 speed falling below [m/s]
O_REFSTEP_T = 10  # time of a step in the slip reference [s] (inf: none)
O_REFSTEP = 11  # size of that step [-]
O_SLOPE = 12  # largest |d mu / d slip| of the stop's roads [-] (stiffness guard)
N_OPTS = 13
STIFF_LIMIT = 2.0
"""Largest ``|J| h`` of a plant step: RK4 is stable below 2.785 on the real axis; a step whose
slip pole ``|J| ~ R^2 Fz mu'_max / (J_w max(v, v_eps))`` would exceed this is sub-stepped
(docs/model.md#numerics: it binds only at low speed, the last metres of a stop)."""
WDECEL_WINDOW = 0.01
"""Realistic sensing: the wheel deceleration the controllers see is the backward difference
of the measured wheel speed over this baseline [s] (an ECU's 10 ms loop; over one 1 ms
sample a 48-tooth reading's jitter and quantisation make it noise)."""
MAX_SPLIT = 256
"""Most sub-steps of one plant step (a stiffer plant is non-physical and ends non-finite)."""

ST_STOPPED = 0
ST_TIMEOUT = 1
ST_NONFINITE = 2
ST_PITCHOVER = 3  # the motorcycle's CG passed over the front contact


@intrinsic
def _data_ptr(typingctx, arr):  # type: ignore[no-untyped-def]
    """Data pointer of an array (for :func:`_borrow`)."""
    sig = types.CPointer(arr.dtype)(arr)

    def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
        ary = context.make_array(signature.args[0])(context, builder, value=args[0])
        return ary.data

    return sig, codegen


@nb.njit(cache=True)
def _borrow(a):
    """A view of ``a`` that carries no reference count.

    numba increments and decrements an array's reference count (atomically) around every
    call that takes it; in the plant step, called ~10^5 times per stop with eight array
    arguments, that was more than half the run time. Views built with ``carray`` on the
    data pointer have no meminfo, so those operations become no-ops. Only valid while
    ``a`` is alive, i.e. inside :func:`run_stop`.
    """
    return nb.carray(_data_ptr(a), a.shape)


@nb.njit(cache=True, nogil=True, error_model="numpy")
def run_stop(
    kernel,
    gains,
    cstate,
    vp,
    wp,
    bp,
    seg_model,
    seg_p,
    seg_at,
    seg_ref,
    demand,
    x,
    opts,
    noise,
    sp,
    gp,
    gs,
    srp,
    rec,
):
    """Run one stop in place.

    Parameters
    ----------
    kernel : cfunc
        Controller kernel (``KERNEL_SIGNATURE``).
    gains : ndarray, shape (n, n_g)
    cstate : ndarray, shape (n, n_s)
        Controller state, updated in place.
    vp, wp, bp : ndarray
        Packed plant.
    seg_model : int64 ndarray, shape (n_seg,)
    seg_p : ndarray, shape (n_seg, n_p)
    seg_at : ndarray, shape (n_seg,)
        Switch point of each segment (segment 0: unused).
    seg_ref : ndarray, shape (n_seg, n)
        Slip reference per segment and wheel.
    demand : ndarray, shape (n,)
        Driver's final demand (command units, A).
    x : ndarray
        Initial state; holds the final state on return.
    opts : ndarray, shape (N_OPTS,)
    noise : ndarray, shape (n_samples, n)
        Wheel-speed noise [rad/s] (read when ``opts[O_NOISE] == 1``).
    sp : ndarray
        Packed sensing (:func:`mrabs_ctrl.sensing.pack_sensing`): ``sp[S_MODE] == 1`` runs
        the realistic sensing (encoders, accelerometer, speed estimate), else the controllers
        see the true body speed and the ideal (or ``opts[O_TEETH]``-tooth) wheel speeds.
    gp : ndarray, shape (N_GP,)
        Packed combined braking and pitch protection (:func:`mrabs_ctrl.pitchguard.pack_guard`);
        when either is on, :func:`mrabs_ctrl.pitchguard.guard_caps` sets the per-wheel
        demand cap of each control sample.
    gs : ndarray, shape (N_GS,)
        Guard state and its time counters, updated in place.
    srp : ndarray
        Packed slip-reference estimator (:func:`mrabs_ctrl.slipref.pack_slipref`):
        ``srp[P_MODE] == 1`` takes the slip reference from the estimate, else ``seg_ref``.
    rec : ndarray, shape (n_rec_max, R_BASE + R_PER_WHEEL * n)
        Recorded samples (``R_*`` layout of :mod:`mrabs_ctrl._simsteps`).

    Returns
    -------
    n_rec : int
        Rows of ``rec`` written.
    status : int
        ``ST_STOPPED``, ``ST_TIMEOUT``, ``ST_NONFINITE`` or ``ST_PITCHOVER``.
    bad : int
        State index that went non-finite, ``-2 - w`` when the controller of wheel ``w``
        returned NaN or inf, -1 otherwise.
    t_end : float
        Time at the end [s].
    """
    n = int(vp[VP_NW])
    ns = x.size
    ip = 5 + 2 * n  # pitch angle in the state
    dt = opts[O_DT]
    n_sub = int(opts[O_NSUB])
    t_ctrl = dt * n_sub
    t_max = opts[O_TMAX]
    v_stop = opts[O_VSTOP]
    v_cut = opts[O_VCUT]
    ramp = opts[O_RAMP]
    teeth = opts[O_TEETH]
    use_noise = opts[O_NOISE] == 1.0
    rec_every = int(opts[O_REC])
    seg_mode = int(opts[O_SEGMODE])
    slope = opts[O_SLOPE]
    v_eps = vp[VP_VEPS]

    k1_ = np.empty(ns)  # stage derivative
    k4_ = np.zeros(ns)  # RK4 increment accumulator
    xt_ = np.empty(ns)
    aux_ = np.zeros((n, N_AUX_PER_WHEEL))
    u_ = np.zeros(n)
    cmd_ = np.zeros(n)
    cap_ = np.zeros(n)  # per-wheel demand cap of the guard (mrabs_ctrl.pitchguard)
    guard = gp[P_COMBINED] == 1.0 or gp[P_PROTECT] == 1.0
    # reference-count-free views for the hot loop (see _borrow)
    k1 = _borrow(k1_)
    k4 = _borrow(k4_)
    xt = _borrow(xt_)
    aux = _borrow(aux_)
    u = _borrow(u_)
    cmd = _borrow(cmd_)
    x = _borrow(x)
    vp = _borrow(vp)
    wp = _borrow(wp)
    bp = _borrow(bp)
    seg_p = _borrow(seg_p)
    meas_ = np.zeros(N_MEAS)
    om_meas_prev_ = np.zeros(n)
    om0_ = np.zeros(n)
    meas = _borrow(meas_)
    om_meas_prev = _borrow(om_meas_prev_)
    om0 = _borrow(om0_)
    # hydraulic transport delay line (plant-step resolution)
    n_delay_ = np.zeros(n, dtype=np.int64)
    n_delay = _borrow(n_delay_)
    for w in range(n):
        if bp[w, BP_TYPE] == HYDRAULIC:
            n_delay[w] = int(round(bp[w, BP_HDELAY] / dt))
    dmax = 1
    for w in range(n):
        dmax = max(dmax, n_delay[w] + 1)
    dline_ = np.zeros((n, dmax))
    dline = _borrow(dline_)
    # encoder: wheel angle in teeth, time of the last two edges (-1: none yet)
    enc_ = np.zeros((3, n))
    enc = _borrow(enc_)
    for w in range(n):
        enc[1, w] = -1.0
        enc[2, w] = -1.0
    # realistic sensing: toothed rings, reference-speed estimator (mrabs_ctrl.sensing)
    realistic = sp[S_MODE] == 1.0
    count_edges = teeth > 0.0 or realistic  # either encoder needs the step's start speeds
    renc_ = np.zeros((n, N_ENC))
    est_ = np.zeros(N_EST)
    om_in_ = np.zeros(n)
    renc = _borrow(renc_)
    est = _borrow(est_)
    om_in = _borrow(om_in_)
    if realistic:
        for w in range(n):
            om_in[w] = x[2 + w]
        encoder_init(renc, om_in, sp)
        v_w = 0.0
        for w in range(n):
            v_w = max(v_w, om_in[w] * wp[w, WP_R])
        estimator_init(est, v_w, x[0], sp)
    # road-adaptive slip reference (mrabs_ctrl.slipref): estimator state, measured actuator
    adaptive = srp[P_MODE] == 1.0
    srs_ = np.zeros((n if adaptive else 1, N_SR))
    ref_ = np.zeros(n)
    act_ = np.zeros(n)
    if adaptive:
        slipref_init(srs_, ref_, srp)
    n_wd = max(1, int(round(WDECEL_WINDOW / t_ctrl))) if realistic else 1
    om_hist_ = np.zeros((n_wd, n))  # the last n_wd samples' measured wheel speeds
    om_hist = _borrow(om_hist_)
    sub_left = 0  # plant steps until the next control sample

    seg = 0
    was_active = False
    t = 0.0
    step = 0
    k = 0
    n_rec = 0
    status = ST_TIMEOUT
    bad = -1
    for w in range(n):
        om_meas_prev[w] = x[2 + w]
    while True:
        seg = road_segment(seg, seg_at, seg_mode, x, t)
        model = seg_model[seg]
        rp = seg_p[seg]
        if sub_left == 0:  # control sample
            sub_left = n_sub
            if realistic:
                v_sig = sense(renc, est, om_in, x, wp, bp, t, t_ctrl, k, ip, sp)
            else:
                ideal_speeds(om_in, x, teeth, enc, t)
                v_sig = x[0]
            active = v_sig > v_cut
            first = active and not was_active
            frac = 1.0 if ramp <= 0.0 else min(t / ramp, 1.0)
            dem_cap = demand
            if guard:  # combined braking / pitch protection: per-wheel caps, ramp included
                guard_caps(
                    cap_,
                    demand,
                    frac,
                    gs,
                    gp,
                    x,
                    om_in,
                    v_sig,
                    est_,
                    realistic,
                    vp,
                    wp,
                    bp,
                    t_ctrl,
                    k,
                )
                dem_cap = cap_
                frac = 1.0
            ref_step = opts[O_REFSTEP] if t >= opts[O_REFSTEP_T] else 0.0
            if adaptive:
                for w in range(n):
                    a = x[2 + n + w]  # the ECU's sensor: coil current or line pressure
                    act_[w] = a if bp[w, BP_TYPE] == HYDRAULIC else field_current_kernel(bp, w, a)
                slipref_update(
                    srs_, ref_, om_in, act_, v_sig, active, vp, wp, bp, t_ctrl, v_eps, srp
                )
            else:
                for w in range(n):
                    ref_[w] = seg_ref[seg, w]
            # wheel deceleration: a backward difference over one sample (ideal sensing), or
            # over WDECEL_WINDOW of encoder speeds (realistic: one sample's difference of a
            # 48-tooth reading is quantisation noise)
            om_old = om_meas_prev
            t_base = t_ctrl
            if realistic:
                om_old = om_hist[k % n_wd] if k >= n_wd else om_hist[0]
                t_base = min(k, n_wd) * t_ctrl
            bad = control_sample(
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
                dem_cap,
                ref_,
                ref_step,
                t,
                t_ctrl,
                frac,
                v_eps,
                k,
                active,
                first,
            )
            if realistic:
                for w in range(n):
                    om_hist[k % n_wd, w] = om_meas_prev[w]
                if active:  # the estimator's probe: its wheel released
                    probe_release(est, cmd)
            was_active = active
            if bad != -1:
                status = ST_NONFINITE
                break
            if k % rec_every == 0 and n_rec < rec.shape[0]:
                plant_rhs(x, cmd, vp, wp, bp, model, rp, k1, aux)
                record_row(
                    rec[n_rec], x, cmd, om_meas_prev, aux, t, active, seg, bp, v_sig, ref_, ref_step
                )
                n_rec += 1
            k += 1
        if x[0] < v_stop:
            status = ST_STOPPED
            break
        if t >= t_max - 0.5 * dt:
            status = ST_TIMEOUT
            break
        actuator_inputs(u, cmd, bp, n_delay, dline, step)
        if count_edges:
            for w in range(n):
                om0[w] = x[2 + w]
        # stiffness guard: the wheel's slip pole grows as 1/v; sub-step where it would
        # leave RK4's stability region (loads from the last right-hand side evaluated)
        stiff = 0.0
        for w in range(n):
            r_w = wp[w, WP_R]
            k_w = r_w * r_w * max(aux[w, AUX_FZ], 0.0) * slope / (wp[w, WP_J] * max(x[0], v_eps))
            stiff = max(stiff, k_w)
        n_split = 1
        if STIFF_LIMIT < stiff * dt < STIFF_LIMIT * MAX_SPLIT:
            n_split = int(math.ceil(stiff * dt / STIFF_LIMIT))
        elif stiff * dt >= STIFF_LIMIT * MAX_SPLIT:  # absurd parameters: let the state show it
            n_split = MAX_SPLIT
        h_split = dt / n_split
        for _ in range(n_split):
            rk4_step(x, u, vp, wp, bp, model, rp, h_split, k1, k4, xt, aux)
            for w in range(n):
                # the brake holds a stopped wheel: it can never turn it backwards
                if x[2 + w] < 0.0:
                    x[2 + w] = 0.0
        if n > 1:
            # pitch: the rear lands once the pitch angle comes back to 0 (plastic impact);
            # the run ends once the CG passes over the front contact
            if x[ip] <= 0.0 and (x[ip] < 0.0 or x[ip + 1] < 0.0):
                land(x, vp, n)
        step += 1
        sub_left -= 1
        t = step * dt  # no accumulated round-off: sample instants stay exact
        bad = first_nonfinite(x)
        if bad != -1:
            status = ST_NONFINITE
            break
        if x[ip] >= vp[VP_THPO]:
            status = ST_PITCHOVER
            break
        if count_edges:
            if realistic:
                encoder_step(renc, om0, x, t, dt, sp)
            else:
                count_encoder_edges(enc, om0, x, t, dt, teeth)
    # keep the owners of the borrowed views alive to the end (numba frees after last use)
    keep = k1_.size + k4_.size + xt_.size + aux_.size + u_.size + cmd_.size + meas_.size
    keep += om_meas_prev_.size + om0_.size + n_delay_.size + dline_.size + enc_.size
    keep += renc_.size + est_.size + om_in_.size + cap_.size
    keep += srs_.size + ref_.size + act_.size + om_hist_.size
    return n_rec, status, bad, t + 0.0 * keep
