"""Tests for :func:`mrabs_ctrl.compare.actuator_sweep` and its figure.

Physics, in closed form (docs/model.md#mr-brake, docs/model.md#magnetic-circuit): the field
torque at ``i_max`` is ``T_H = (2 pi N / 3) tau_y(H) (r_o^3 - r_i^3)`` and the off-state drag
``T_mu = pi N mu_p (r_o^4 - r_i^4) omega / (2 h)``. In the reduced circuit (ideal steel, no
leakage) the fluid field is ``H = n_c i / (N h)`` exactly; the sweep re-winds the coil with
``n_c`` proportional to ``N h``, so at turns that scale exactly ``H`` is held: ``T_H`` is
proportional to ``N`` and independent of ``h``, while ``T_mu h`` is constant. The supply
check is ``V_s >= R_c i_max`` with ``R_c = rho_Cu n_c 2 pi (r_w + d_w / 2) / (pi d^2 / 4)``.
Quarter car at 15 m/s on wet asphalt, one cheap controller per test, keeps the file fast.
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import math

import numpy as np
import pytest
from matplotlib.figure import Figure

from mrabs_ctrl import load_design, make_controller, simulate
from mrabs_ctrl.brake import field_torque, viscous_torque
from mrabs_ctrl.compare import ActuatorSweep, actuator_sweep, compare_brakes
from mrabs_ctrl.compare.actuator import (
    BRAKE_NUMBERS,
    RUN_KEYS,
    SWEEP_QUANTITIES,
    apply_quantity,
    with_eddy,
)
from mrabs_ctrl.design.check import DRAG_SPEED, check_design
from mrabs_ctrl.errors import DesignError, InputError
from mrabs_ctrl.magnetic.brake_model import brake_circuit
from mrabs_ctrl.magnetic.circuit import solve_flux
from mrabs_ctrl.plots.actuator import actuator_sweep_figure
from mrabs_ctrl.yield_law import field_volume, yield_stress_of_law

SPEED = 15.0  # [m/s]
ROAD = "asphalt_wet"
COPPER_20C = 1.68e-8  # copper resistivity at 20 °C [Ohm m] (CRC Handbook)


def _carlson(phi: float, h: float) -> float:
    """Carlson yield stress [Pa] at field ``h`` [A/m] (Carlson 2005)."""
    return 271.7e3 * phi**1.5239 * math.tanh(6.33e-6 * h)


def _reduced_field_torque(mr) -> float:
    """``T_H`` at ``i_max`` with ``H = n_c i_max / (N h)`` (ideal steel, no leakage)."""
    h = mr.coil.turns * mr.driver.i_max / (mr.faces * mr.gap)
    return (
        2
        * math.pi
        * mr.faces
        / 3
        * _carlson(mr.yield_stress.phi, h)
        * (mr.r_outer**3 - mr.r_inner**3)
    )


def _coil_resistance(mr) -> float:
    """``R_c`` [Ohm] of the winding at 20 °C from its wire and window (closed form)."""
    c, m = mr.coil, mr.magnetic
    mean_turn = 2 * math.pi * (m.housing_inner_radius - c.window_depth / 2)
    return COPPER_20C * c.turns * mean_turn / (math.pi * c.wire_diameter**2 / 4)


@pytest.fixture(scope="module")
def qc():
    return load_design("quarter_car")


@pytest.fixture(scope="module")
def reduced(qc):
    """The quarter car with the reduced circuit and 120 turns (so 6 and 12 faces, 0.8 and
    1.6 mm re-wind to whole turns at the same field)."""
    mr = qc.brakes[0].mr
    mr = dataclasses.replace(
        mr,
        magnetic=dataclasses.replace(mr.magnetic, steel="ideal", leakage="none"),
        coil=dataclasses.replace(
            mr.coil, turns=120, wire_diameter=0.002, insulated_diameter=0.00207
        ),
    )
    return check_design(dataclasses.replace(qc, brakes=(dataclasses.replace(qc.brakes[0], mr=mr),)))


@pytest.fixture(scope="module")
def faces_sweep(reduced) -> ActuatorSweep:
    return actuator_sweep(
        reduced, "faces", [6, 12], controllers=("bang_bang",), road=ROAD, speed=SPEED, workers=2
    )


@pytest.fixture(scope="module")
def gap_sweep(reduced) -> ActuatorSweep:
    return actuator_sweep(
        reduced, "gap", [0.0008, 0.0016], controllers=("bang_bang",), road=ROAD, speed=SPEED
    )


def test_field_torque_is_proportional_to_faces_at_fixed_field(reduced, faces_sweep) -> None:
    t_h = np.array(faces_sweep.brake["wheel"]["field_torque_max"])
    np.testing.assert_array_equal(faces_sweep.brake["wheel"]["turns"], [60.0, 120.0])
    per_face = _reduced_field_torque(reduced.brakes[0].mr) / reduced.brakes[0].mr.faces
    np.testing.assert_allclose(t_h, per_face * np.array(faces_sweep.values), rtol=1e-12)
    assert faces_sweep.brake_units["field_torque_max"] == "N m"


def test_gap_at_fixed_field_leaves_field_torque_and_scales_drag_inversely(
    reduced, gap_sweep
) -> None:
    mr = reduced.brakes[0].mr
    np.testing.assert_array_equal(gap_sweep.brake["wheel"]["turns"], [96.0, 192.0])
    t_h = np.array(gap_sweep.brake["wheel"]["field_torque_max"])
    np.testing.assert_allclose(t_h, _reduced_field_torque(mr), rtol=1e-12)
    omega = DRAG_SPEED / reduced.vehicle.wheels[0].radius
    drag = np.array(gap_sweep.brake["wheel"]["drag_torque_100kmh"])
    closed = math.pi * mr.faces * mr.viscosity * (mr.r_outer**4 - mr.r_inner**4) * omega / 2
    np.testing.assert_allclose(drag * np.array(gap_sweep.values), closed, rtol=1e-12)  # ∝ 1/h
    for h, t in zip(gap_sweep.values, drag, strict=True):
        assert t == float(viscous_torque(dataclasses.replace(mr, gap=h), omega))


def test_rewinding_holds_the_field_and_fills_the_window(qc) -> None:
    """On the shipped (nonlinear, leaky) circuit: the design's own faces give it back; other
    faces keep ``n_c / (N h)`` to half a turn, the thickest wire that fits (one 10 um step
    thicker would not), and ``T_H`` equals the circuit's field through the yield law."""
    assert apply_quantity(qc, "faces", qc.brakes[0].mr.faces) == qc
    assert apply_quantity(qc, "gap", qc.brakes[0].mr.gap) == qc
    mr0 = qc.brakes[0].mr
    for n in (6, 18):
        mr = apply_quantity(qc, "faces", n).brakes[0].mr
        assert abs(mr.coil.turns - mr0.coil.turns * n / mr0.faces) <= 0.5
        thicker = dataclasses.replace(
            mr.coil,
            wire_diameter=mr.coil.wire_diameter + 1e-5,
            insulated_diameter=mr.coil.insulated_diameter + 1e-5,
        )
        bigger = dataclasses.replace(qc.brakes[0], mr=dataclasses.replace(mr, coil=thicker))
        with pytest.raises(DesignError, match="does not fit"):
            check_design(dataclasses.replace(qc, brakes=(bigger,)))
        h = solve_flux(brake_circuit(mr), mr.coil.turns * mr.driver.i_max).h_fluid
        t_circuit = field_volume(mr) * float(yield_stress_of_law(mr.yield_stress, h))
        assert float(field_torque(mr, mr.driver.i_max)) == pytest.approx(t_circuit, rel=1e-12)


def test_efficiencies_are_in_the_unit_interval(faces_sweep, gap_sweep) -> None:
    for sweep in (faces_sweep, gap_sweep):
        effs = [*sweep.mr["bang_bang"]["efficiency"], sweep.hydraulic["bang_bang"]["efficiency"]]
        assert all(0.0 < e <= 1.0 for e in effs), effs
        assert all(m is None for m in sweep.refused["bang_bang"])
        assert all(m is None for m in sweep.rejected)


def test_batch_equals_a_direct_simulate_and_compare_call(reduced, faces_sweep) -> None:
    mod = apply_quantity(reduced, "faces", 6)
    ctrl = make_controller("bang_bang", mod, road=ROAD)
    res = simulate(mod, ctrl, road=ROAD, speed=SPEED, brake="mr")
    for key in RUN_KEYS:
        assert faces_sweep.mr["bang_bang"][key][0] == res.metrics[key]  # bit-identical
    ref = compare_brakes(reduced, "bang_bang", road=ROAD, speed=SPEED).hydraulic
    assert faces_sweep.hydraulic["bang_bang"]["efficiency"] == ref.efficiency
    assert faces_sweep.hydraulic["bang_bang"]["stopping_distance"] == ref.stopping_distance


def test_sweep_is_deterministic(reduced, gap_sweep) -> None:
    again = actuator_sweep(
        reduced,
        "gap",
        [0.0008, 0.0016],
        controllers=("bang_bang",),
        road=ROAD,
        speed=SPEED,
        workers=1,
    )
    assert json.dumps(again.to_dict()) == json.dumps(gap_sweep.to_dict())


def test_supply_below_rc_imax_is_rejected_per_value(qc) -> None:
    """``V_s = R_c i_max`` from the closed-form resistance: 1 % below it the design is
    rejected (one line naming the field, no stop, NaN numbers); 1 % above it runs."""
    mr = qc.brakes[0].mr
    v_min = _coil_resistance(mr) * mr.driver.i_max
    sweep = actuator_sweep(
        qc,
        "supply_voltage",
        [0.99 * v_min, 1.01 * v_min],
        controllers=("bang_bang",),
        road=ROAD,
        speed=SPEED,
    )
    low, high = sweep.rejected
    assert "brakes.wheel.mr.driver.supply_voltage" in low and "R_c i_max" in low
    assert len(low.splitlines()) == 1 and high is None
    eff = sweep.mr["bang_bang"]["efficiency"]
    assert math.isnan(eff[0]) and 0.0 < eff[1] <= 1.0
    assert all(math.isnan(v[0]) and math.isfinite(v[1]) for v in sweep.brake["wheel"].values())
    assert f"rejected {0.99 * v_min:.4g}: " in sweep.to_text()
    with pytest.raises(DesignError, match=r"brakes\.wheel\.mr\.driver\.supply_voltage"):
        actuator_sweep(qc, "supply_voltage", [0.5 * v_min], controllers=("bang_bang",))


def _rise(mr, eddy: str) -> float:
    no = dataclasses.replace(mr, magnetic=dataclasses.replace(mr.magnetic, eddy=eddy))
    return BRAKE_NUMBERS["rise_time"][1](no, None)


def test_without_eddy_currents_the_coil_rises_no_slower(qc) -> None:
    """Open loop at 24 V: the 10-90 % rise at full supply without eddy currents is never
    slower than with solid steel (ODE tolerance 1e-6 relative)."""
    mr = apply_quantity(qc, "supply_voltage", 24.0).brakes[0].mr
    assert _rise(mr, "none") <= _rise(mr, "solid") * (1 + 1e-6)


@pytest.mark.slow  # six coil transients (~1 s each); quick: the 24 V eddy comparison
def test_a_higher_supply_rises_no_slower(qc) -> None:
    """Open loop: the rise at full supply never grows with the supply, with and without
    eddy currents (ODE tolerance 1e-6 relative)."""
    mrs = [apply_quantity(qc, "supply_voltage", v).brakes[0].mr for v in (12.0, 48.0, 200.0)]
    for eddy in ("solid", "none"):
        r = [_rise(mr, eddy) for mr in mrs]
        assert all(b <= a * (1 + 1e-6) for a, b in itertools.pairwise(r)), (eddy, r)


def test_no_eddy_never_brakes_worse_on_the_same_controller(qc) -> None:
    """One bang-bang controller, designed once, on the solid-steel and the eddy-free brake at
    two supplies: the eddy-free brake never stops with a lower efficiency. This ordering is
    measured, not a theorem: it held by 0.03-0.09 in every case tried (PID, SMC, bang-bang
    designed once; 12-200 V; both shipped designs; 15 and 27.8 m/s). The supply has no such
    ordering on a closed loop: a higher supply shortens the rise but can shift a limit
    cycle (bang-bang without eddy currents: 0.9138 at 24 V, 0.9107 at 48 V, here);
    docs/actuator_sweep.md lists the cases at 100 km/h."""
    ctrl = make_controller("bang_bang", qc, road=ROAD)
    for v in (12.0, 48.0):
        solid = apply_quantity(qc, "supply_voltage", v)
        none = with_eddy(solid, "none")
        effs = [
            simulate(d, ctrl, road=ROAD, speed=SPEED, brake="mr").metrics["efficiency"]
            for d in (solid, none)
        ]
        assert effs[1] >= effs[0] - 1e-12, (v, effs)


def test_eddy_option_sets_the_swept_wheels_steel(qc) -> None:
    sweep = actuator_sweep(
        qc, "supply_voltage", [48.0], eddy="none", controllers=("bang_bang",), speed=SPEED
    )
    assert sweep.eddy == "none" and qc.brakes[0].mr.magnetic.eddy == "solid"
    direct = simulate(
        with_eddy(qc, "none"), make_controller("bang_bang", with_eddy(qc, "none"), road=ROAD),
        road=ROAD, speed=SPEED, brake="mr",
    )  # fmt: skip
    assert sweep.mr["bang_bang"]["efficiency"][0] == direct.metrics["efficiency"]
    ref = compare_brakes(qc, "bang_bang", road=ROAD, speed=SPEED).hydraulic
    assert sweep.hydraulic["bang_bang"]["efficiency"] == ref.efficiency  # unmodified design
    with pytest.raises(InputError, match="choose from solid, none"):
        actuator_sweep(qc, "gap", [0.001], eddy="laminated", controllers=("bang_bang",))


def test_one_wheel_only() -> None:
    moto = load_design("motorcycle")
    mod = apply_quantity(moto, "faces", 10, wheel="front")
    assert (mod.brakes[0].mr.faces, mod.brakes[1].mr) == (10, moto.brakes[1].mr)
    with pytest.raises(DesignError, match="unknown wheel"):
        apply_quantity(moto, "faces", 10, wheel="middle")


@pytest.mark.parametrize(
    ("quantity", "values", "error", "match"),
    [
        ("gap", [], InputError, "at least one value"),
        ("gap", [math.nan], InputError, "finite"),
        ("faces", [2.5], InputError, "whole number"),
        ("gap", [-0.001], DesignError, r"brakes\.wheel\.mr\.gap"),
        ("faces", [0], DesignError, r"brakes\.wheel\.mr\.faces"),
        ("supply_voltage", [1.0], DesignError, r"brakes\.wheel\.mr\.driver\.supply_voltage"),
        ("turns", [1.0], InputError, "choose from supply_voltage, gap, faces"),
    ],
)
def test_bad_values_raise_before_any_stop(qc, quantity, values, error, match) -> None:
    with pytest.raises(error, match=match):
        actuator_sweep(qc, quantity, values, controllers=("bang_bang",), speed=SPEED)


def test_unknown_controller_raises(qc) -> None:
    with pytest.raises(InputError, match="unknown controller"):
        actuator_sweep(qc, "gap", [0.001], controllers=("pdi",), speed=SPEED)


def test_table_dict_and_figure(faces_sweep) -> None:
    d = faces_sweep.to_dict()
    assert d["values"] == [6.0, 12.0] and d["unit"] == "-" and set(SWEEP_QUANTITIES) >= {"faces"}
    assert d["rejected"] == [None, None] and d["eddy"] == "solid"
    json.dumps(d)
    text = faces_sweep.to_text()
    assert "faces [-]" in text and "hydraulic reference, bang_bang" in text
    fig = actuator_sweep_figure(faces_sweep)
    assert isinstance(fig, Figure)
    top, middle, bottom = fig.axes
    assert len(top.lines) == 2  # the MR line and the dashed hydraulic reference
    assert top.lines[1].get_linestyle() == "--"
    np.testing.assert_array_equal(
        top.lines[0].get_ydata(), faces_sweep.mr["bang_bang"]["efficiency"]
    )
    np.testing.assert_array_equal(
        middle.lines[0].get_ydata(), 1e3 * np.array(faces_sweep.brake["wheel"]["rise_time"])
    )
    assert len(bottom.lines) == 2  # field torque and lock torque
    two = actuator_sweep_figure([faces_sweep, dataclasses.replace(faces_sweep, eddy="none")])
    assert len(two.axes[0].lines) == 3  # two MR lines, one hydraulic reference
    with pytest.raises(ValueError, match="share"):
        actuator_sweep_figure([faces_sweep, dataclasses.replace(faces_sweep, quantity="gap")])


@pytest.mark.slow  # three controllers (PID designs ~4 s each), 2 x 3 designs, 100 km/h
def test_supply_and_eddy_study_at_100_kmh(qc) -> None:
    """The study's sweep: efficiency in (0, 1] wherever the design is valid, the hydraulic
    reference equal to compare_brakes for each controller, the same numbers on a re-run."""
    names = ("pid", "smc", "bang_bang")
    sweeps = [
        actuator_sweep(qc, "supply_voltage", [12.0, 48.0, 200.0], eddy=e, controllers=names)
        for e in ("solid", "none")
    ]
    for s in sweeps:
        for c in names:
            effs = s.mr[c]["efficiency"]
            assert all(0.0 < e <= 1.0 for e in effs), (c, effs)
            ref = compare_brakes(qc, c, road=ROAD).hydraulic
            assert s.hydraulic[c]["efficiency"] == ref.efficiency
    assert sweeps[0].hydraulic == sweeps[1].hydraulic


@pytest.mark.slow
def test_motorcycle_faces_sweep_at_100_kmh() -> None:
    """The real circuit: T_H per value equals the circuit's field through the yield law,
    and grows with N (the field is held to half a turn); efficiencies in (0, 1]."""
    moto = load_design("motorcycle")
    sweep = actuator_sweep(moto, "faces", [4, 8, 12], road=ROAD)
    for c in sweep.controllers:
        effs = [e for e in sweep.mr[c]["efficiency"] if not math.isnan(e)]
        assert effs and all(0.0 < e <= 1.0 for e in effs)
    for w in ("front", "rear"):
        t_h = np.array(sweep.brake[w]["field_torque_max"])
        assert np.all(np.diff(t_h) > 0.0)
    for k, n in enumerate((4, 8, 12)):
        mod = apply_quantity(moto, "faces", n)
        for w, wb in zip(("front", "rear"), mod.brakes, strict=True):
            mr = wb.mr
            h = solve_flux(brake_circuit(mr), mr.coil.turns * mr.driver.i_max).h_fluid
            t = field_volume(mr) * float(yield_stress_of_law(mr.yield_stress, h))
            assert sweep.brake[w]["field_torque_max"][k] == pytest.approx(t, rel=1e-12)
