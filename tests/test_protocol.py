"""The controller protocol: a user's controller runs in the loop without touching it."""

from __future__ import annotations

import dataclasses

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
from mrabs_ctrl.magnetic.brake_model import coil_time_constant


@nb.cfunc(KERNEL_SIGNATURE)
def _pi_kernel(g, s, m):
    """A user's PI slip law in current: i = kp e + ki int e dt, e = slip_ref - slip, with the
    integral and the output kept in [0, demand] (anti-windup by clamping)."""
    e = m[M_SLIP_REF] - m[M_SLIP]
    s[0] = min(max(s[0] + g[0] * e * m[M_DT], 0.0), m[M_DEMAND])
    return min(max(s[0] + g[1] * e, 0.0), m[M_DEMAND])


def actuator_time(design, wheel: int) -> float:
    """The active actuator's small-signal lag [s], read from the design: the coil's
    (L_inc / (R_c + K) plus the eddy secondary) or the hydraulic lag plus its delay."""
    wb = design.brakes[wheel]
    if design.brake == "mr":
        return coil_time_constant(wb.mr)
    return wb.hydraulic.lag + wb.hydraulic.delay


def _pi_controller(design, road=None, zero_ratio=3.0):
    """Gains from the actuator alone, so the same law suits any brake: the integral slews
    ``i_max`` per unit slip error in one actuator time constant, ``ki = i_max / tau``, and the
    PI zero sits ``zero_ratio`` times below the actuator's corner, ``kp = zero_ratio ki tau``
    (the integral acts slower than the actuator can follow, so it does not wind the slip past
    the friction peak while the coil is still building up)."""
    rows = []
    for w, wb in enumerate(design.brakes):
        i_max, tau = wb.mr.driver.i_max, actuator_time(design, w)
        rows.append((i_max / tau, zero_ratio * i_max))
    gains = np.array(rows)
    return Controller("user_pi", gains, np.zeros((len(rows), 1)), _pi_kernel, {})


@pytest.mark.parametrize("brake", ["mr", "hydraulic"])
def test_user_controller_registers_and_brakes_without_lock(brake):
    """A user's law, registered by name, runs in the compiled loop on either actuator (the
    derived coil's lag is ~0.16 s, the hydraulic 30 ms) without locking and beats no ABS."""
    register_controller("user_pi_test", _pi_controller)
    try:
        qc = dataclasses.replace(load_design("quarter_car"), brake=brake)
        ctrl = make_controller("user_pi_test", qc)
        assert ctrl.gains[0, 0] == pytest.approx(
            qc.brakes[0].mr.driver.i_max / actuator_time(qc, 0)
        )
        res = simulate(qc, ctrl, road="asphalt_wet")
        none = simulate(qc, "none", road="asphalt_wet")
        assert none.metrics["lock_time"] > 0.0
        assert res.metrics["lock_time"] == 0.0
        assert res.metrics["stopping_distance"] < none.metrics["stopping_distance"]
        # a hand-set PI is no designed controller, but clearly better than locking
        assert res.metrics["efficiency"] > none.metrics["efficiency"] + 0.1
    finally:
        CONTROLLERS.pop("user_pi_test")


def test_step_with_a_measurement_equals_the_vector_form():
    qc = load_design("quarter_car")
    ctrl = _pi_controller(qc)
    ki, kp = ctrl.gains[0]
    meas = Measurement(dt=1e-3, slip=0.05, slip_ref=0.1, demand=20.0, i_max=20.0)
    a = ctrl.step(ctrl.init(), meas)
    b = ctrl.step(ctrl.init(), meas.to_array())
    assert a[0] == b[0] == pytest.approx(ki * 0.05 * 1e-3 + kp * 0.05)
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
