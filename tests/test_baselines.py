"""Tests for the baseline controllers: slip bang-bang and the rule-based (Bosch-style) cycle.

Kernel tests drive :meth:`Controller.step` sample by sample through the phases of the
state machine; two cheap closed-loop stops check behaviour that only the loop shows.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

from conftest import meas as _meas
from mrabs_ctrl import make_controller, simulate
from mrabs_ctrl.compare import fast_actuator
from mrabs_ctrl.controllers.actuator import actuator_time
from mrabs_ctrl.controllers.baselines import (
    PHASES,
    bang_bang_controller,
    rule_based_controller,
)
from mrabs_ctrl.controllers.baselines import rule_based as rb_mod
from mrabs_ctrl.controllers.protocol import (
    M_CURRENT,
    M_SLIP,
    M_SLIP_REF,
    M_V,
)
from mrabs_ctrl.design.params import G
from mrabs_ctrl.magnetic.brake_model import coil_time_constant

DT = 1e-3  # control sample time [s]
DEMAND = 6.0  # driver's demand = I_max [A]
RADIUS = 0.31  # [m]
OMEGA = 25.0 / RADIUS  # wheel at 25 m/s [rad/s]


meas = functools.partial(_meas, v=25.0, omega=OMEGA, radius=RADIUS, current=1.0, i_max=DEMAND)


# --- bang-bang ---------------------------------------------------------------------------------
def test_bang_bang_relay_without_hysteresis(qc) -> None:
    c = bang_bang_controller(qc, lead=0.0)  # the MATLAB example's plain relay
    s = c.init()
    u, s = c.step(s, meas(slip=0.05, ref=0.1, first=1.0))
    assert u == DEMAND  # slip below the reference: full demand
    u, s = c.step(s, meas(slip=0.1001, ref=0.1))
    assert u == 0.0  # above: release
    u, s = c.step(s, meas(slip=0.0999, ref=0.1))
    assert u == DEMAND
    u, s = c.step(s, meas(slip=0.05, ref=0.1, demand=2.5))
    assert u == 2.5  # follows the (ramping) demand


def test_bang_bang_hysteresis_band_keeps_the_last_decision(qc) -> None:
    h = 0.04  # band [ref - h/2, ref + h/2] = [0.08, 0.12]
    c = bang_bang_controller(qc, hysteresis=h, lead=0.0)
    s = c.init()
    outs = []
    for slip in (0.05, 0.11, 0.125, 0.11, 0.09, 0.079, 0.09, 0.121):
        u, s = c.step(s, meas(slip=slip, ref=0.1))
        outs.append(u)
    #          below  in band  above  in band  in band  below  in band  above
    assert outs == [DEMAND, DEMAND, 0.0, 0.0, 0.0, DEMAND, DEMAND, 0.0]


def test_bang_bang_release_level_inactive_and_restart(qc) -> None:
    c = bang_bang_controller(qc, release_level=0.25)
    s = c.init()
    u, s = c.step(s, meas(slip=0.3, ref=0.1))
    assert u == pytest.approx(0.25 * DEMAND)
    u, s = c.step(s, meas(slip=0.3, ref=0.1, active=0.0))
    assert u == DEMAND  # below the ABS cut-off: the driver's demand
    u, s = c.step(s, meas(slip=0.1, ref=0.1, first=1.0))
    assert u == DEMAND  # restarts applying when ABS engages (inside the zero band)


BAD_BB = [
    {"hysteresis": -0.01},
    {"hysteresis": 1.0},
    {"release_level": 1.0},
    {"hysteresis": np.nan},
    {"lead": -0.1},
    {"lead": np.inf},
    {"rate_filter": -1.0},
]


@pytest.mark.parametrize("kwargs", BAD_BB)
def test_bang_bang_rejects_bad_options(qc, kwargs) -> None:
    with pytest.raises(ValueError, match="bang_bang"):
        bang_bang_controller(qc, **kwargs)


def test_bang_bang_is_registered(qc, mc) -> None:
    c = make_controller("bang_bang", qc, road="snow", hysteresis=0.01)
    assert c.name == "bang_bang" and c.gains.shape == (1, 4)
    assert make_controller("bang_bang", mc).n_wheels == 2


def test_bang_bang_hysteresis_slows_the_limit_cycle(qc) -> None:
    """A relay with hysteresis in a lagged loop oscillates slower and wider (describing
    function of a hysteretic relay: the -1/N locus moves away from the real axis)."""
    runs = [
        simulate(qc, bang_bang_controller(qc, hysteresis=h), road="asphalt_wet", speed=20.0)
        for h in (0.0, 0.05)
    ]
    narrow, wide = (r.metrics for r in runs)
    assert wide["abs_cycles"] < narrow["abs_cycles"]
    assert wide["slip_rms"] > narrow["slip_rms"]
    assert narrow["lock_time"] == 0.0 and wide["lock_time"] == 0.0


def test_bang_bang_lead_switches_on_the_predicted_slip(qc) -> None:
    """The lead relay switches on ``lambda + t_lead dlambda/dt`` with ``t_lead = lead *
    tau_a`` from the design: a slip rising at a constant rate ``r`` below the reference is
    released once ``lambda + t_lead r`` reaches it (a first-order prediction through the
    actuator lag), i.e. ``t_lead r`` of slip early; the plain relay only at the reference."""
    tau = actuator_time(qc, 0)
    lead = bang_bang_controller(qc, rate_filter=0.0)
    plain = bang_bang_controller(qc, lead=0.0)
    assert lead.gains[0, 2] == pytest.approx(tau) and plain.gains[0, 2] == 0.0
    assert lead.info["actuator_time"] == (tau,)
    ref, rate = 0.1, 0.2  # [-], [1/s]
    slips = 0.02 + rate * DT * np.arange(600)
    first_off = {}
    for key, c in (("lead", lead), ("plain", plain)):
        s = c.init()
        for k, lam in enumerate(slips):
            u, s = c.step(s, meas(slip=lam, ref=ref, first=float(k == 0)))
            if u == 0.0:
                first_off[key] = lam
                break
    assert first_off["plain"] > ref >= first_off["plain"] - rate * DT
    assert first_off["lead"] == pytest.approx(ref - rate * tau, abs=2 * rate * DT)


def test_bang_bang_lead_vanishes_on_a_fast_actuator(qc) -> None:
    """tau_a -> 0: the lead relay is the plain relay, command for command."""
    fast = fast_actuator(qc)
    tau = actuator_time(fast, 0)
    assert tau < 1e-3
    # slips on a 0.01 grid offset 0.005 from the reference, steps of at most one grid point
    # per sample: the lead tau * |dlambda/dt| <= tau/DT * 0.01 cannot cross 0.005
    rng = np.random.default_rng(3)
    slips = np.clip(0.105 + 0.01 * np.cumsum(rng.integers(-1, 2, 400)), 0.005, 0.995)
    assert 0.01 * tau / DT < 0.005
    a, b = bang_bang_controller(fast), bang_bang_controller(fast, lead=0.0)
    sa, sb = a.init(), b.init()
    diff, seen = 0, set()
    for k, lam in enumerate(slips):
        m = meas(slip=lam, ref=0.1, first=float(k == 0))
        ua, sa = a.step(sa, m)
        ub, sb = b.step(sb, m)
        diff += ua != ub
        seen.add(ua)
    assert diff == 0 and seen == {0.0, DEMAND}  # the relay switched both ways


def test_bang_bang_lead_prevents_the_lock_the_coil_lag_causes(mc) -> None:
    """Motorcycle on dry concrete from 20 m/s (tuning road and speed, not the validation
    matrix): the plain relay keeps applying for about tau_a after the slip has passed its
    reference and the lagging coil carries a wheel into lock; on the fast actuator of the
    same torque the plain relay does not lock (the lag is the cause), and with the lead
    (tau_a read from the design) the slow coil does not lock either. Pitch protection off:
    its front cap (on by default since issue 12) would hold the plain relay's command below
    the lock, which is not what is tested here."""
    fast = fast_actuator(mc)
    kw = dict(road="concrete_dry", speed=20.0, pitch_protection="off")
    plain_fast = simulate(fast, bang_bang_controller(fast, lead=0.0), **kw).metrics
    plain = simulate(mc, bang_bang_controller(mc, lead=0.0), **kw).metrics
    led = simulate(mc, bang_bang_controller(mc), **kw)
    assert plain_fast["lock_time"] == 0.0
    assert plain["lock_time"] > 0.0
    assert led.stopped and led.metrics["lock_time"] == 0.0
    assert led.metrics["efficiency"] <= 1.0


# --- rule-based ---------------------------------------------------------------------------------
A_MINUS, A_PLUS, A_BIG = 1.4 * G, 0.8 * G, 4.5 * G


def relative(qc, release=200.0, reapply=20.0, build=9.0, hold=0.0165) -> dict:
    """The factory's actuator-relative options that give these rates [A/s] and hold [s] on
    the quarter car's brake (rates in i_max / tau_a, times in tau_a)."""
    i_max, tau = qc.brakes[0].mr.driver.i_max, actuator_time(qc, 0)
    return {
        "release_rate": release * tau / i_max,
        "reapply_rate": reapply * tau / i_max,
        "build_rate": build * tau / i_max,
        "hold_time": hold / tau,
    }


# the actuator-aware parts off: the command is the field, a fixed -a, no phase-4 hold
INSTANT = dict(actuator_model=0.0, divergence_slip=0.0, release_hold=0.0, build_memory_rate=0.0)


@pytest.fixture()
def rb(qc):
    """The kernel tests' cycle in absolute numbers: release 200 A/s, reapply 20 A/s,
    build 9 A/s, hold 16.5 ms, for an instant actuator (:data:`INSTANT`)."""
    return rule_based_controller(
        qc,
        a_minus=A_MINUS,
        a_plus=A_PLUS,
        a_big=A_BIG,
        speed_drop=0.5,
        speed_drop_fraction=0.03,
        reapply_step=0.6,
        release_floor=0.2,
        **INSTANT,
        **relative(qc),
    )


def phase(state: np.ndarray) -> int:
    return int(state[0, 0])


def test_rule_based_full_cycle_step_by_step(rb) -> None:
    s = rb.init()
    # phase 1: build with the driver's demand
    u, s = rb.step(s, meas(decel=5.0, first=1.0))
    assert phase(s) == 1 and u == DEMAND
    # -a exceeded -> phase 2: hold
    u, s = rb.step(s, meas(decel=A_MINUS + 60.0))
    assert phase(s) == 2 and u == DEMAND
    # still beyond -a: the wheel falls behind the -a line by 60 m/s^2 * t; with
    # 0.03 * 25 m/s = 0.75 m/s > 0.5 m/s the absolute 0.5 m/s applies: 0.54 m/s after 9 ms
    n_hold = 0
    while phase(s) == 2:
        u, s = rb.step(s, meas(decel=A_MINUS + 60.0))
        n_hold += 1
        assert n_hold < 50
    assert n_hold == 9 and u == DEMAND
    # phase 3: release at 200 A/s = 0.2 A per sample, down to the floor 0.2 * 6 A
    assert phase(s) == 3
    u, s = rb.step(s, meas(decel=A_MINUS + 10.0))
    assert u == pytest.approx(DEMAND - 0.2)
    for _ in range(40):
        u, s = rb.step(s, meas(decel=A_MINUS + 10.0))
    assert phase(s) == 3 and u == pytest.approx(0.2 * DEMAND)
    # deceleration back below -a -> phase 4: hold
    u, s = rb.step(s, meas(decel=5.0))
    assert phase(s) == 4 and u == pytest.approx(0.2 * DEMAND)
    # reacceleration beyond +a (but below +A): still hold
    u, s = rb.step(s, meas(decel=-(A_PLUS + 5.0)))
    assert phase(s) == 4 and u == pytest.approx(0.2 * DEMAND)
    # beyond +A -> phase 5: reapply at 20 A/s = 0.02 A per sample
    u1, s = rb.step(s, meas(decel=-(A_BIG + 10.0)))
    assert phase(s) == 5
    u2, s = rb.step(s, meas(decel=-(A_BIG + 10.0)))
    assert u2 - u1 == pytest.approx(0.02)
    # back between +a and +A -> phase 6: hold
    u3, s = rb.step(s, meas(decel=-(A_PLUS + 5.0)))  # (the last reapply increment)
    assert phase(s) == 6 and u3 == pytest.approx(u2 + 0.02)
    u3b, s = rb.step(s, meas(decel=-(A_PLUS + 5.0)))
    assert phase(s) == 6 and u3b == u3
    # below +a -> phase 7: jump to i_min + 0.6 (i_lock - i_min), then build at 9 A/s
    u4, s = rb.step(s, meas(decel=2.0))
    i_min, i_lock = 0.2 * DEMAND, DEMAND
    assert phase(s) == 7 and u4 == pytest.approx(i_min + 0.6 * (i_lock - i_min))
    u5, s = rb.step(s, meas(decel=2.0))
    assert u5 - u4 == pytest.approx(9.0 * DT)
    # -a exceeded again -> phase 2 (hold), a new cycle
    u6, s = rb.step(s, meas(decel=A_MINUS + 1.0))
    assert phase(s) == 2 and u6 == pytest.approx(u5 + 9.0 * DT)
    u7, s = rb.step(s, meas(decel=A_MINUS + 1.0))
    assert phase(s) == 2 and u7 == u6


def test_rule_based_false_alarm_returns_to_slow_build(rb) -> None:
    """A -a crossing that falls back without a release: before any release (no memory of
    a lock level) the driver's build resumes; after one, the slow build."""
    s = rb.init()
    _, s = rb.step(s, meas(decel=0.0, first=1.0, demand=2.0))
    u, s = rb.step(s, meas(decel=A_MINUS + 1.0, demand=2.2))
    assert phase(s) == 2 and u == 2.2
    u, s = rb.step(s, meas(decel=A_MINUS - 1.0, demand=2.4))  # fell back: a build crossing
    assert phase(s) == 1 and u == 2.2  # no release yet: back to the driver's build
    u, s = rb.step(s, meas(decel=0.0, demand=2.6))
    assert phase(s) == 1 and u == 2.6  # the driver's demand
    # a real release, then a new false alarm: slow build
    _, s = rb.step(s, meas(decel=A_MINUS + 600.0))  # -> 2
    _, s = rb.step(s, meas(decel=A_MINUS + 600.0))  # 0.6 m/s behind -> 3
    assert phase(s) == 3
    _, s = rb.step(s, meas(decel=-(A_PLUS + 5.0)))  # -> 4
    _, s = rb.step(s, meas(decel=-(A_PLUS + 5.0)))  # +a seen
    u, s = rb.step(s, meas(decel=0.0))  # +a over -> 7
    assert phase(s) == 7
    u, s = rb.step(s, meas(decel=A_MINUS + 1.0))  # -> 2
    assert phase(s) == 2
    u, s = rb.step(s, meas(decel=A_MINUS - 1.0))  # false alarm after a release
    assert phase(s) == 7
    u2, s = rb.step(s, meas(decel=0.0))
    assert u2 - u == pytest.approx(9.0 * DT)  # slow build, not the driver's ramp


def test_rule_based_hold_freezes_the_modelled_field(qc) -> None:
    """Holds freeze the command at the internal actuator model, a first-order lag
    ``tau_a`` of the command: after k samples of a constant command c from zero it is
    ``c (1 - (tau/(tau + dt))^k)`` (backward Euler), not the command itself, which a slow
    coil has not reached."""
    c = rule_based_controller(qc, divergence_slip=0.0)
    tau = actuator_time(qc, 0)
    s = c.init()
    k = 40
    for j in range(k):
        u, s = c.step(s, meas(decel=0.0, first=float(j == 0)))
        assert u == DEMAND and phase(s) == 1
    u, s = c.step(s, meas(decel=A_MINUS + 1.0))  # -a: hold
    i_hat = DEMAND * (1.0 - (tau / (tau + DT)) ** k)
    assert phase(s) == 2 and u == pytest.approx(i_hat, rel=1e-12) and u < 0.3 * DEMAND
    u2, s = c.step(s, meas(decel=A_MINUS + 1.0))
    assert u2 == u  # held


def test_rule_based_divergence_threshold_scales_with_wheel_speed(qc) -> None:
    """A wheel's deceleration exceeds the body's by ``v dlambda/dt``: the threshold is
    ``min(a_minus, a_ref + divergence_slip / tau_a * omega R)``. The same deceleration
    (below a_minus) is a divergence at 3 m/s and not at 25 m/s."""
    c = rule_based_controller(qc, actuator_model=0.0)
    rate = rb_mod.DIVERGENCE_SLIP / max(actuator_time(qc, 0), rb_mod.ACTUATOR_TIME_FLOOR)
    assert c.gains[0, rb_mod._RB_LRATE] == pytest.approx(rate)
    a_ref = 2.0  # a stable wheel on snow [m/s^2]
    for v_w, diverging in ((3.0, True), (25.0, False)):
        s = c.init()
        om = v_w / RADIUS
        ramp = np.concatenate([np.linspace(0.0, a_ref, 2000), np.full(1000, a_ref)])
        for j, d in enumerate(ramp):  # a_ref follows the stable wheel's deceleration
            _, s = c.step(s, meas(decel=d, omega=om, first=float(j == 0)))
        assert phase(s) == 1
        assert s[0, rb_mod._S_AREF] == pytest.approx(a_ref, rel=1e-3)
        dec = a_ref + 1.5 * rate * 3.0  # above the 3 m/s threshold, below a_minus
        assert dec < A_MINUS and dec < a_ref + rate * 25.0
        _, s = c.step(s, meas(decel=dec, omega=om))
        assert (phase(s) == 2) == diverging


def test_rule_based_relative_speed_drop_at_low_speed(rb) -> None:
    """At 5 m/s the threshold is 3 % of the wheel speed, 0.15 m/s, not 0.5 m/s."""
    s = rb.init()
    om = 5.0 / RADIUS
    _, s = rb.step(s, meas(decel=0.0, omega=om, first=1.0))
    _, s = rb.step(s, meas(decel=A_MINUS + 40.0, omega=om))
    n = 0
    while phase(s) == 2:
        _, s = rb.step(s, meas(decel=A_MINUS + 40.0, omega=om))
        n += 1
    assert n == 4  # 0.16 m/s > 0.15 m/s after 4 samples of 40 m/s^2 excess


def test_rule_based_low_friction_releases_further_without_reacceleration(rb) -> None:
    s = rb.init()
    _, s = rb.step(s, meas(first=1.0))
    _, s = rb.step(s, meas(decel=A_MINUS + 600.0))  # -> 2
    _, s = rb.step(s, meas(decel=A_MINUS + 600.0))  # 0.6 m/s behind -> 3
    assert phase(s) == 3
    u, s = rb.step(s, meas(decel=3.0))  # -> 4
    assert phase(s) == 4
    held = [rb.step(s, meas(decel=3.0))]
    for _ in range(15):
        held.append(rb.step(held[-1][1], meas(decel=3.0)))
    assert all(x[0] == pytest.approx(u) for x in held)  # hold for hold_time = 16.5 ms
    s = held[-1][1]
    u_a, s = rb.step(s, meas(decel=3.0))
    u_b, s = rb.step(s, meas(decel=3.0))
    assert phase(s) == 4 and u_b == pytest.approx(u_a - 0.2) and u_a < u  # releasing on


def test_rule_based_stable_wheel_without_reacceleration_is_rebuilt(rb) -> None:
    """A release that brings a still-stable wheel back shows no reacceleration +a; after
    recover_time (2 actuator time constants by default) without it, and without the wheel
    diverging again, the cycle rebuilds (phase 7) instead of waiting at a low command."""
    s = rb.init()
    _, s = rb.step(s, meas(first=1.0))
    _, s = rb.step(s, meas(decel=A_MINUS + 600.0))  # -> 2
    _, s = rb.step(s, meas(decel=A_MINUS + 600.0))  # -> 3
    _, s = rb.step(s, meas(decel=3.0))  # -> 4
    assert phase(s) == 4
    wait = rb.gains[0, rb_mod._RB_TREC]
    assert wait == pytest.approx(rb_mod.RECOVER_TIME * actuator_time_of(rb))
    n = 0
    while phase(s) == 4:
        _, s = rb.step(s, meas(decel=3.0))
        n += 1
        assert n < 10_000
    assert phase(s) == 7 and n == pytest.approx(wait / DT, abs=1.5)


def test_rule_based_stops_on_a_dry_road_with_the_slow_coil(qc) -> None:
    """Quarter car on dry concrete from 25 m/s with the derived coil: the fast build
    crosses -a before the friction peak. The cycle without the actuator model (the command
    taken for the field) and without the phase-4 bound releases the still-stable wheel,
    which comes back without reacceleration, and waits at zero command: the car rolls on
    past a locked wheel's stopping distance (or does not stop). The defaults stop shorter
    than a locked wheel, without lock: the hold freezes the modelled field, the crossing
    falls back (a false alarm) and the driver's build resumes."""
    kw = dict(road="concrete_dry", speed=25.0)
    none = simulate(qc, "none", **kw).metrics
    res = simulate(qc, make_controller("rule_based", qc), **kw)
    assert res.stopped and res.metrics["lock_time"] == 0.0
    assert res.metrics["stopping_distance"] < none["stopping_distance"]
    old = simulate(qc, make_controller("rule_based", qc, recover_time=1e6, **INSTANT), **kw)
    assert not old.stopped or old.metrics["stopping_distance"] > none["stopping_distance"]


def test_rule_based_actuator_model_prevents_the_lock_the_coil_lag_causes(qc) -> None:
    """Quarter car on snow from 20 m/s (not a validation cell): the cycle for an instant
    actuator (:data:`INSTANT`, the earlier thresholds) holds the coil's *command* while its
    field rises on and confirms the divergence late; the eddy-limited release then comes
    too late and the wheel locks. On the fast actuator of the same torque the same cycle
    does not lock (the lag is the cause); with the actuator model, the speed-scaled
    divergence threshold and the phase-4 hold (the defaults) the coil does not lock."""
    fast = fast_actuator(qc)
    old = dict(INSTANT, speed_drop=0.5, speed_drop_fraction=0.03, reapply_step=0.6)
    kw = dict(road="snow", speed=20.0)
    none = simulate(qc, "none", **kw).metrics
    old_fast = simulate(fast, rule_based_controller(fast, **old), **kw).metrics
    old_coil = simulate(qc, rule_based_controller(qc, **old), **kw).metrics
    new = simulate(qc, rule_based_controller(qc), **kw)
    assert old_fast["lock_time"] == 0.0
    assert old_coil["lock_time"] > 0.0
    assert new.stopped and new.metrics["lock_time"] == 0.0
    assert new.metrics["stopping_distance"] < none["stopping_distance"]


def actuator_time_of(ctrl) -> float:
    return ctrl.info["actuator_time"][0]


def test_rule_based_rates_scale_with_the_actuator(qc) -> None:
    """The same relative constants on the derived coil (small-signal lag ~0.16 s) and on the
    hydraulic brake (20 ms lag + 10 ms delay): rates [A/s] are RATE * i_max / tau_a, holds
    HOLD * tau_a, tau_a read from the design; a near-instant actuator is held at the floor."""
    import dataclasses

    i_max = qc.brakes[0].mr.driver.i_max
    hyd = dataclasses.replace(qc, brake="hydraulic")
    wb = qc.brakes[0]
    fast = fast_actuator(qc)
    fast_mr = fast.brakes[0].mr
    taus = {
        "mr": coil_time_constant(wb.mr),
        "hydraulic": wb.hydraulic.lag + wb.hydraulic.delay,
        "fast": rb_mod.ACTUATOR_TIME_FLOOR,
    }
    assert taus["mr"] > taus["hydraulic"] > taus["fast"] > coil_time_constant(fast_mr)
    for key, d in (("mr", qc), ("hydraulic", hyd), ("fast", fast)):
        g = rule_based_controller(d).gains[0]
        tau = taus[key]
        assert g[rb_mod._RB_RREL] == pytest.approx(rb_mod.RELEASE_RATE * i_max / tau)
        assert g[rb_mod._RB_RAPP] == pytest.approx(rb_mod.REAPPLY_RATE * i_max / tau)
        assert g[rb_mod._RB_RSLOW] == pytest.approx(rb_mod.BUILD_RATE * i_max / tau)
        assert g[rb_mod._RB_THOLD] == pytest.approx(rb_mod.HOLD_TIME * tau)
        assert g[rb_mod._RB_TREC] == pytest.approx(rb_mod.RECOVER_TIME * tau)


def test_rule_based_locked_wheel_is_released(rb) -> None:
    """A stopped wheel shows no deceleration; the lock test catches it in any phase."""
    s = rb.init()
    u, s = rb.step(s, meas(first=1.0))
    for _ in range(3):
        u, s = rb.step(s, meas(decel=0.0, omega=0.0))
    assert phase(s) == 3
    assert u == pytest.approx(DEMAND - 0.2)  # released on the third locked sample
    for _ in range(40):
        u, s = rb.step(s, meas(decel=0.0, omega=0.0))
    assert u == 0.0 and phase(s) == 3


def test_rule_based_respects_demand_and_cutoff(rb) -> None:
    s = rb.init()
    u, s = rb.step(s, meas(first=1.0, demand=1.0))
    assert u == 1.0
    _, s = rb.step(s, meas(decel=A_MINUS + 1.0, demand=1.0))  # -> 2
    _, s = rb.step(s, meas(decel=A_MINUS - 1.0, demand=1.0))  # -> 7, builds
    for _ in range(200):
        u, s = rb.step(s, meas(decel=0.0, demand=1.0))
        assert 0.0 <= u <= 1.0
    assert s[0, 1] <= 1.0  # the stored command never winds up above the demand
    u, s = rb.step(s, meas(active=0.0, demand=3.0))
    assert u == 3.0 and phase(s) == 1


def test_rule_based_never_reads_slip_speed_reference_or_current(rb) -> None:
    """Garbage in M_SLIP, M_V, M_SLIP_REF and M_CURRENT changes nothing."""
    rng = np.random.default_rng(7)
    decels = np.concatenate(
        [
            np.linspace(0, 30, 40),
            np.full(20, 40.0),
            np.linspace(40, -80, 60),
            np.linspace(-80, 0, 80),
            rng.normal(0.0, 25.0, 300),
        ]
    )
    omegas = np.linspace(OMEGA, 0.2 * OMEGA, decels.size)
    s_a, s_b = rb.init(), rb.init()
    visited = set()
    for k, (d, om) in enumerate(zip(decels, omegas, strict=True)):
        m_a = meas(decel=d, omega=om, first=float(k == 0))
        m_b = m_a.copy()
        m_b[[M_SLIP, M_V, M_SLIP_REF, M_CURRENT]] = rng.uniform(-1e3, 1e3, 4)
        u_a, s_a = rb.step(s_a, m_a)
        u_b, s_b = rb.step(s_b, m_b)
        assert u_a == u_b
        np.testing.assert_array_equal(s_a, s_b)
        visited.add(phase(s_a))
    assert visited <= set(PHASES)
    assert {1, 2, 3, 4, 7} <= visited  # the sequence exercises the cycle


def test_rule_based_closed_loop_ignores_the_slip_reference(qc) -> None:
    """In closed loop the reference the simulator hands over makes no difference."""
    c = make_controller("rule_based", qc)
    a, b = (simulate(qc, c, road="asphalt_wet", speed=15.0, slip_ref=ref) for ref in (0.05, 0.3))
    assert a.metrics["stopping_distance"] == b.metrics["stopping_distance"]
    np.testing.assert_array_equal(a.i_cmd, b.i_cmd)
    assert a.metrics["lock_time"] == 0.0


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"a_minus": 0.0}, "a_minus"),
        ({"build_rate": np.inf}, "build_rate"),
        ({"a_plus": 50.0, "a_big": 40.0}, "a_big"),
        ({"hold_time": -1.0}, "hold_time"),
        ({"reapply_step": 1.5}, "reapply_step"),
        ({"release_floor": 1.0}, "release_floor"),
        ({"release_hold": 1.5}, "release_hold"),
        ({"actuator_model": -1.0}, "actuator_model"),
        ({"divergence_slip": np.nan}, "divergence_slip"),
        ({"build_memory_rate": -0.1}, "build_memory_rate"),
    ],
)
def test_rule_based_rejects_bad_options(qc, kwargs, match) -> None:
    with pytest.raises(ValueError, match=match):
        rule_based_controller(qc, **kwargs)


def test_rule_based_registered_per_wheel(mc) -> None:
    c = make_controller("rule_based", mc, road="snow")
    assert c.name == "rule_based" and c.n_wheels == 2
    assert c.info["a_minus"] == pytest.approx(1.4 * G)
    np.testing.assert_array_equal(c.init()[:, 0], [1.0, 1.0])  # both wheels start in phase 1
