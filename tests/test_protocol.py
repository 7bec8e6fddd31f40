"""The controller protocol: a user's controller runs in the loop without touching it."""

from __future__ import annotations

import numba as nb
import numpy as np
import pytest

from mrabs_ctrl import (
    Controller,
    Measurement,
    load_design,
    make_controller,
    register_controller,
    simulate,
)
from mrabs_ctrl.controllers import CONTROLLERS
from mrabs_ctrl.controllers.protocol import (
    KERNEL_SIGNATURE,
    M_DEMAND,
    M_DT,
    M_SLIP,
    M_SLIP_REF,
    N_MEAS,
)


@nb.cfunc(KERNEL_SIGNATURE)
def _integral_kernel(g, s, m):
    """A pure integral slip controller: i += ki (slip_ref - slip) dt, kept in [0, demand]."""
    i = s[0] + g[0] * (m[M_SLIP_REF] - m[M_SLIP]) * m[M_DT]
    i = min(max(i, 0.0), m[M_DEMAND])
    s[0] = i
    return i


def _integral_controller(design, road=None, ki=400.0):
    n = design.vehicle.n_wheels
    return Controller("integral", np.full((n, 1), ki), np.zeros((n, 1)), _integral_kernel, {})


def test_user_controller_registers_and_brakes_without_lock():
    register_controller("integral_test", _integral_controller)
    try:
        qc = load_design("quarter_car")
        ctrl = make_controller("integral_test", qc)
        res = simulate(qc, ctrl, road="asphalt_wet")
        none = simulate(qc, "none", road="asphalt_wet")
        assert res.metrics["lock_time"] == 0.0
        assert res.metrics["stopping_distance"] < none.metrics["stopping_distance"]
        # a bare integral law is slow (0.79 here) but clearly better than locking (0.65)
        assert res.metrics["efficiency"] > none.metrics["efficiency"] + 0.1
    finally:
        CONTROLLERS.pop("integral_test")


def test_step_with_a_measurement_equals_the_vector_form():
    qc = load_design("quarter_car")
    ctrl = _integral_controller(qc)
    meas = Measurement(dt=1e-3, slip=0.05, slip_ref=0.1, demand=6.0, i_max=6.0)
    a = ctrl.step(ctrl.init(), meas)
    b = ctrl.step(ctrl.init(), meas.to_array())
    assert a[0] == b[0] == pytest.approx(400.0 * 0.05 * 1e-3)
    np.testing.assert_array_equal(a[1], b[1])
    assert meas.to_array().shape == (N_MEAS,)
    # the state passed in is not modified
    s0 = ctrl.init()
    ctrl.step(s0, meas)
    assert s0[0, 0] == 0.0


def test_result_has_x_alias():
    qc = load_design("quarter_car")
    res = simulate(qc, "none", speed=8.0)
    assert res.x is res.s and res.x[-1] > 0
