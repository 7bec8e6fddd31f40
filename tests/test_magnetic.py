"""The brake's magnetic circuit and coil: closed forms, energy closure, bounds, transients."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

from mrabs_ctrl.brake import yield_stress
from mrabs_ctrl.design.params import CarlsonLaw, MRBrake
from mrabs_ctrl.errors import DesignError
from mrabs_ctrl.magnetic import (
    MU0,
    STEEL_1010_FEMM,
    STEEL_1010_FROHLICH,
    CarlsonFluid,
    CoilDynamics,
    CoilWinding,
    Driver,
    LinearMaterial,
    MagneticCircuit,
    TabulatedBH,
    check_supply,
    energy_check,
    fall_time,
    flux_linkage,
    flux_path,
    flux_tables,
    rise_time,
    solve_flux,
    step_response,
    time_constant,
    validate_winding,
)
from mrabs_ctrl.magnetic.bh import incremental_permeability
from mrabs_ctrl.magnetic.circuit import leakage_factor, validate_circuit
from mrabs_ctrl.magnetic.response import eddy_conductance, limited_rate, voltage_step

FLUID = CarlsonFluid(0.32)  # MRF-132DG
CURVES = [FLUID, CarlsonFluid(0.40), STEEL_1010_FROHLICH, TabulatedBH.steel_1010(),
          LinearMaterial(4.0)]  # fmt: skip


def front(**kw: object) -> MagneticCircuit:
    """Today's front-brake fluid geometry with a plausible steel return (estimate)."""
    args: dict[str, object] = dict(faces=8, gap=1e-3, r_inner=0.05, r_outer=0.11,
                                   disc_thickness=2e-3, plate_thickness=0.025,
                                   housing_inner_radius=0.13, housing_thickness=0.015,
                                   fluid=FLUID)  # fmt: skip
    args.update(kw)
    return MagneticCircuit(**args)  # type: ignore[arg-type]


def reduced(mu_r: float = 5.0) -> MagneticCircuit:
    return front(fluid=LinearMaterial(mu_r), steel=None, leakage_permeance=0.0)


# --- B-H curves ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("h", "b", "w"), [(100e3, 0.52, None), (158e3, 0.67, 40e3), (300e3, 0.89, 91e3)]
)
def test_carlson_values(h: float, b: float, w: float | None) -> None:
    # Carlson (2005): B = 1.91 phi^1.133 (1 - exp(-10.97 mu0 H)) + mu0 H, phi = 0.32
    exact = 1.91 * 0.32**1.133 * (1 - math.exp(-10.97 * MU0 * h)) + MU0 * h
    assert float(FLUID.b(h)) == pytest.approx(exact, rel=1e-14)
    assert float(FLUID.b(h)) == pytest.approx(b, abs=0.01)
    if w is not None:  # ∫ H dB: 40.07 and 91.52 kJ/m^3
        assert float(FLUID.energy(FLUID.b(h))) == pytest.approx(w, rel=0.01)


@pytest.mark.parametrize("curve", CURVES, ids=lambda c: type(c).__name__)
def test_inverse_and_energy(curve: object) -> None:
    h = np.concatenate(([0.0, 1e-3, 1.0], np.logspace(1, 7, 61)))
    h = np.concatenate((h, -h[1:]))
    back = curve.h(curve.b(h))  # type: ignore[attr-defined]
    assert np.all(np.abs(back - h) <= 1e-10 * np.abs(h))
    assert np.all(np.diff(curve.b(np.sort(h))) > 0)  # type: ignore[attr-defined]
    for hk in (50.0, 2e3, 1.58e5, 3e5, 2e6):
        b = float(curve.b(hk))  # type: ignore[attr-defined]
        # ∫_0^B H dB by quadrature in H, with dB/dH by central differences
        kinks = list(STEEL_1010_FEMM[0][STEEL_1010_FEMM[0] < hk])
        num, _ = quad(lambda x: x * float(incremental_permeability(curve, x)), 0.0, hk,
                      limit=400, points=kinks)  # fmt: skip
        assert float(curve.energy(b)) == pytest.approx(num, rel=1e-6)  # type: ignore[attr-defined]
        co = float(curve.coenergy(hk))  # type: ignore[attr-defined]
        assert co + float(curve.energy(b)) == pytest.approx(b * hk, rel=1e-12)  # type: ignore[attr-defined]


def test_steel_fit_to_femm_points() -> None:
    h, b = STEEL_1010_FEMM
    err = np.abs(STEEL_1010_FROHLICH.b(h) - b)
    assert err.max() < 0.17  # the low-field toe
    assert err[b >= 0.5].max() < 0.12 and err[b >= 1.5].max() < 0.06
    mu_i = 1 + STEEL_1010_FROHLICH.js / (MU0 * STEEL_1010_FROHLICH.hk)
    assert 1000 < mu_i < 2000
    assert float(STEEL_1010_FROHLICH.b(1e7)) - MU0 * 1e7 == pytest.approx(2.016, abs=1e-3)


# --- magnetic circuit ------------------------------------------------------------------------


@pytest.mark.parametrize("mu_r", [1.0, 5.0, 60.0])
def test_reduced_case_exact(mu_r: float) -> None:
    c, n = reduced(mu_r), 300
    i = np.array([0.5, 3.0, 6.0])
    sol = solve_flux(c, n * i)
    np.testing.assert_allclose(sol.h_fluid, n * i / (c.faces * c.gap), rtol=1e-9)
    l_exact = MU0 * mu_r * n**2 * c.gap_area / (c.faces * c.gap)
    np.testing.assert_allclose(flux_linkage(c, n, i) / i, l_exact, rtol=1e-9)
    tab = flux_tables(c, n, 6.0, n=11)
    assert tab.inductance == pytest.approx(l_exact, rel=1e-9)
    assert tab.inductance_incremental == pytest.approx(l_exact, rel=1e-9)
    assert tab.energy == pytest.approx(0.5 * l_exact * 36.0, rel=1e-9)


def test_leakage_factor_linear() -> None:
    # ideal steel, linear fluid: sigma = P_l / P_pack = P_l N h / (mu0 mu_r A)
    c = front(fluid=LinearMaterial(5.0), steel=None, leakage_permeance=3e-7)
    sigma = 3e-7 * c.faces * c.gap / (MU0 * 5.0 * c.gap_area)
    assert float(leakage_factor(c, 1000.0)) == pytest.approx(sigma, rel=1e-9)


@pytest.mark.parametrize(
    "c",
    [front(), front(steel=TabulatedBH.steel_1010()), front(leakage_permeance=0.0),
     front(plate_thickness=0.006, housing_thickness=0.004)],  # saturated steel
    ids=["frohlich", "femm-table", "no-leakage", "saturated"],
)  # fmt: skip
def test_energy_closure(c: MagneticCircuit) -> None:
    chk = energy_check(c, 300, 6.0)
    assert chk.relative_error < 1e-6  # the bar is 1 %
    assert chk.quadrature_error < 1e-7 * chk.field
    assert chk.field > 0.0


def test_field_upper_bound_and_ordering() -> None:
    n, i = 300, np.linspace(0.0, 12.0, 13)
    bound = n * i / (8 * 1e-3)
    ideal = solve_flux(front(steel=None, leakage_permeance=0.0), n * i).h_fluid
    np.testing.assert_allclose(ideal, bound, rtol=1e-9)
    no_leak = solve_flux(front(leakage_permeance=0.0), n * i).h_fluid
    full = solve_flux(front(), n * i).h_fluid
    thin = solve_flux(front(plate_thickness=0.006, housing_thickness=0.004), n * i).h_fluid
    assert np.all(full <= no_leak) and np.all(no_leak <= ideal * (1 + 1e-12))
    assert np.all(thin[1:] < full[1:])  # thinner steel saturates, less field
    assert thin[-1] < 0.5 * bound[-1]


def test_today_front_brake_cannot_lock() -> None:
    # n_c i / (N h) = 225 kA/m even with ideal steel and no leakage: T_H < 1.05 * 865 N m
    mr = MRBrake(8, 0.05, 0.11, 1e-3, 0.112, CarlsonLaw(0.32),
                 None, None, None, None)  # fmt: skip
    tab = flux_tables(front(steel=None, leakage_permeance=0.0), 300, 6.0, n=5, mr=mr)
    k_h = 2 * math.pi * 8 / 3 * (0.11**3 - 0.05**3)
    assert tab.yield_stress is not None
    np.testing.assert_allclose(tab.yield_stress, yield_stress(mr, tab.h_fluid), rtol=1e-14)
    assert k_h * tab.yield_stress[-1] < 1.05 * 865.0


def test_tables_inverse_is_exact() -> None:
    c, n = front(), 300
    tab = flux_tables(c, n, 6.0, n=41)
    assert np.all(np.diff(tab.flux_linkage) > 0) and np.all(np.diff(tab.current_of_psi) > 0)
    np.testing.assert_allclose(flux_linkage(c, n, tab.current_of_psi), tab.psi_grid,
                               rtol=1e-9, atol=1e-12)  # fmt: skip


def test_circuit_validation() -> None:
    with pytest.raises(DesignError, match=r"x.toml: brake.housing_thickness = 0.0 m") as e:
        validate_circuit(front(housing_thickness=0.0), "x.toml", "brake")
    assert "\n" not in str(e.value)
    with pytest.raises(DesignError, match=r"r_inner .* area"):
        validate_circuit(front(r_inner=0.12))
    with pytest.raises(DesignError, match="housing_inner_radius"):
        flux_path(front(housing_inner_radius=0.10))


# --- coil ------------------------------------------------------------------------------------


def test_coil_sizing_by_hand() -> None:
    w = CoilWinding(turns=400, wire_diameter=1.0e-3, insulated_diameter=1.06e-3,
                    window_inner_radius=0.12, window_depth=0.02, window_length=0.03,
                    fill=0.7)  # fmt: skip
    # R = rho l / A = 1.68e-8 * 400 * 2 pi 0.13 / (pi 0.5e-3^2) = 6.9888 Ohm
    assert w.resistance() == pytest.approx(1.68e-8 * 400 * 0.26 / 0.25e-6, rel=1e-12)
    assert w.resistance() == pytest.approx(6.9888, abs=1e-4)
    assert w.resistance(120.0) == pytest.approx(6.9888 * (1 + 0.00393 * 100), abs=1e-3)
    assert w.copper_mass == pytest.approx(8960 * 400 * 2 * math.pi * 0.13 * math.pi * 0.25e-6)
    # 4 * 0.7 * 0.02 * 0.03 / (pi 1.06e-3^2) = 475.9
    assert w.max_turns == 475
    a_ins = math.pi * 1.06e-3**2 / 4
    assert w.max_turns * a_ins <= 0.7 * 0.02 * 0.03 < (w.max_turns + 1) * a_ins
    validate_winding(w)


def test_coil_design_errors() -> None:
    base = dict(wire_diameter=1.0e-3, insulated_diameter=1.06e-3, window_inner_radius=0.12,
                window_depth=0.02, window_length=0.03)  # fmt: skip
    with pytest.raises(DesignError, match=r"f.toml: front.coil.turns = 476 does not fit") as e:
        validate_winding(CoilWinding(turns=476, **base), "f.toml", "front.coil")  # type: ignore[arg-type]
    assert "\n" not in str(e.value) and "fewer turns" in str(e.value)
    with pytest.raises(DesignError, match="insulated_diameter"):
        validate_winding(CoilWinding(turns=10, **{**base, "insulated_diameter": 0.9e-3}))  # type: ignore[arg-type]
    w = CoilWinding(turns=400, **base)  # type: ignore[arg-type]
    with pytest.raises(DesignError, match=r"coil.supply_voltage = 24.0 V is below R_c i_max"):
        check_supply(w, 6.0, 24.0)  # 6.99 Ohm * 6 A = 41.9 V
    check_supply(w, 3.0, 24.0)
    with pytest.raises(DesignError, match="supply_voltage"):
        check_supply(w, 3.0, 24.0, temperature=150.0)  # hot coil: 10.6 Ohm * 3 A


# --- coil dynamics ---------------------------------------------------------------------------


@pytest.fixture(scope="module")
def linear_coil() -> tuple[CoilDynamics, float]:
    c = reduced(5.0)
    tab = flux_tables(c, 300, 6.0, n=21)
    return CoilDynamics(tab, 2.0), tab.inductance


def test_linear_step_closed_forms(linear_coil: tuple[CoilDynamics, float]) -> None:
    coil, l_c = linear_coil
    r, tau, i_max = 2.0, linear_coil[1] / 2.0, 6.0
    for vs in (24.0, 48.0):
        a = r * i_max / vs  # i(t) = (V/R)(1 - exp(-t/tau))
        t_rise = tau * math.log((1 - 0.1 * a) / (1 - 0.9 * a))
        assert rise_time(coil, Driver(vs, True, i_max)) == pytest.approx(t_rise, rel=1e-6)
        t_fall = tau * math.log((i_max + vs / r) / (0.1 * i_max + vs / r))
        assert fall_time(coil, Driver(vs, True, i_max)) == pytest.approx(t_fall, rel=1e-6)
    vf = 0.7
    t_free = tau * math.log((i_max + vf / r) / (0.1 * i_max + vf / r))
    assert fall_time(coil, Driver(24.0, False, i_max)) == pytest.approx(t_free, rel=1e-6)
    assert time_constant(coil) == pytest.approx(l_c / r, rel=1e-6)


def test_eddy_lag_adds_to_electrical(linear_coil: tuple[CoilDynamics, float]) -> None:
    # linear coil + eddy secondary G: tau = L/R + G L / n^2 (electrical plus eddy lag)
    coil, l_c = linear_coil
    g = 2000.0
    eddy = CoilDynamics(coil.tables, 2.0, g)
    assert time_constant(eddy) == pytest.approx(l_c / 2.0 + g * l_c / 300**2, rel=1e-6)


@pytest.mark.slow  # stiff ODE (~1.2 s); quick: test_linear_step_closed_forms
def test_nonlinear_rise_against_quadrature_and_bound() -> None:
    c, n, r, vs, i_max = front(), 300, 2.0, 24.0, 6.0
    coil = CoilDynamics(flux_tables(c, n, i_max), r)
    t10, t90, t100 = voltage_step(coil, vs, 0.0, (0.6, 5.4, 6.0))

    # independent: t(i1 -> i2) = ∫ psi'(i) / (V - R i) di, by parts with psi(i) from the circuit
    def t_between(i1: float, i2: float) -> float:
        psi = lambda x: float(flux_linkage(c, n, x))  # noqa: E731
        rest, _ = quad(lambda x: psi(x) * r / (vs - r * x) ** 2, i1, i2, epsrel=1e-10)
        return psi(i2) / (vs - r * i2) - psi(i1) / (vs - r * i1) - rest

    assert t90 - t10 == pytest.approx(t_between(0.6, 5.4), rel=1e-3)
    psi_max = float(flux_linkage(c, n, i_max))
    assert t100 >= psi_max / vs  # the flux must be built at <= V_s
    d_psi = float(flux_linkage(c, n, 5.4) - flux_linkage(c, n, 0.6))
    assert rise_time(coil, Driver(vs, True, i_max)) >= d_psi / vs


def test_current_loop_settles_within_limits() -> None:
    coil = CoilDynamics(flux_tables(front(), 300, 6.0, n=61), 2.0)
    drv = Driver(24.0, False, 6.0, loop_gain=8.0)
    res = step_response(coil, drv, 4.0, t_end=3.0)
    assert res.current[-1] == pytest.approx(4.0, rel=1e-4)
    assert np.all(res.voltage <= 24.0) and np.all(res.voltage >= -0.7)
    assert np.all(np.diff(res.field_current) >= -1e-9)  # no overshoot below: monotone rise


@pytest.mark.slow  # ~2.5 s of stiff ODE; quick: test_linear_step_closed_forms
def test_eddy_current_respects_amplifier_limit() -> None:
    # a strong eddy secondary would let the coil current jump far above i_max at full
    # supply; the amplifier holds it at i_max and the field rises more slowly than without
    tab = flux_tables(front(), 100, 12.0, n=61)
    plain, eddy = CoilDynamics(tab, 0.4), CoilDynamics(tab, 0.4, eddy_conductance(front()))
    drv = Driver(48.0, True, 12.0, loop_gain=50.0)
    assert limited_rate(eddy, 48.0, 0.0, -12.0, 12.0)[1] == 12.0  # unlimited: ~70 A
    res = step_response(eddy, drv, 12.0, t_end=1.0)
    assert np.all(np.abs(res.current) <= 12.0 + 1e-9)
    assert res.field_current[-1] == pytest.approx(12.0, rel=1e-3)
    assert rise_time(eddy, drv) > rise_time(plain, drv)
    assert fall_time(eddy, drv) > fall_time(plain, drv)


def test_sizing_reaches_the_torque_and_fits() -> None:
    from mrabs_ctrl.magnetic.sizing import size_for_torque

    mr = MRBrake(10, 0.05, 0.11, 0.5e-3, 0.112, CarlsonLaw(0.32),
                 None, None, None, None)  # fmt: skip
    sb = size_for_torque(mr, front(), 910.0, 12.0, 0.02)
    validate_winding(sb.winding)
    assert sb.winding.turns * 12.0 >= sb.mmf > (sb.winding.turns - 1) * 12.0
    tab = flux_tables(sb.circuit, sb.winding.turns, 12.0, n=5, mr=mr)
    k_h = 2 * math.pi * 10 / 3 * (0.11**3 - 0.05**3)
    assert tab.yield_stress is not None
    assert 910.0 <= k_h * tab.yield_stress[-1] < 915.0
    # the plates carry the target flux at 1.5 T at the pack's area-median radius
    sol = solve_flux(sb.circuit, sb.mmf)
    assert float(np.max(np.abs(sol.b_steel))) < 1.6


# --- sizing and summary ---------------------------------------------------------------------


def test_sizing_mmf_is_the_circuit_root() -> None:
    # the explicit MMF (yield law inverted, mmf(Phi_gap)) against root-finding on solve_flux
    from mrabs_ctrl.magnetic.sizing import size_for_torque

    mr = MRBrake(8, 0.05, 0.11, 1e-3, 0.112, CarlsonLaw(0.32), None, None, None, None)
    sb = size_for_torque(mr, front(), 880.0, 20.0, 0.02)
    k_h = 2 * math.pi * 8 / 3 * (0.11**3 - 0.05**3)
    h = float(solve_flux(sb.circuit, sb.mmf).h_fluid)
    assert k_h * float(yield_stress(mr, h)) == pytest.approx(880.0, rel=1e-9)
    with pytest.raises(ValueError, match="saturated field torque"):
        size_for_torque(mr, front(), 2000.0, 20.0, 0.02)  # K_H * 47 kPa = 1730 N m at most


@pytest.mark.parametrize(("design", "w"), [("motorcycle", 1), ("quarter_car", 0)])
def test_full_supply_times_against_the_ode_reference(design: str, w: int) -> None:
    # quadrature along the tables (brake_report) and along the circuit (the sizing's
    # estimate) against solve_ivp at rtol 1e-11 (response.rise_time / fall_time)
    from mrabs_ctrl.design import load_design
    from mrabs_ctrl.magnetic.brake_model import brake_driver, coil_dynamics
    from mrabs_ctrl.magnetic.sizing import rise_time_estimate
    from mrabs_ctrl.magnetic.summary import brake_report

    mr = load_design(design).brakes[w].mr
    rep = brake_report(mr)
    coil, drv = coil_dynamics(mr), brake_driver(mr)
    assert rep.rise_time == pytest.approx(rise_time(coil, drv), rel=1e-3)
    assert rep.fall_time == pytest.approx(fall_time(coil, drv), rel=1e-3)
    assert rise_time_estimate(mr) == pytest.approx(rep.rise_time, rel=1e-3)
    from mrabs_ctrl.magnetic.brake_model import coil_model

    cm = coil_model(mr)
    d_psi = np.diff(np.interp([0.1 * cm.i_max, 0.9 * cm.i_max], cm.current, cm.psi_of_i))[0]
    assert rep.rise_time >= d_psi / drv.supply_voltage  # the flux is built at <= V_s


def test_full_supply_times_linear_closed_form() -> None:
    # linear coil psi = L i, no eddy: rise tau ln((1 - 0.1 a)/(1 - 0.9 a)), a = R i / V
    from mrabs_ctrl.magnetic.summary import full_supply_times

    l_c, r, vs, i_max = 0.3, 2.0, 24.0, 6.0
    cur = np.linspace(0.0, i_max, 3)
    tau, a = l_c / r, r * i_max / vs
    rise, fall = full_supply_times(cur, l_c * cur, r, 0.0, vs, i_max)
    assert rise == pytest.approx(tau * math.log((1 - 0.1 * a) / (1 - 0.9 * a)), rel=1e-6)
    assert fall == pytest.approx(tau * math.log((i_max + vs / r) / (0.1 * i_max + vs / r)), 1e-6)
    _, free = full_supply_times(cur, l_c * cur, r, 0.0, vs, i_max, bridge=False)
    assert free == pytest.approx(tau * math.log((i_max + 0.7 / r) / (0.1 * i_max + 0.7 / r)), 1e-6)


def test_brake_mass_by_hand() -> None:
    from mrabs_ctrl.design import load_design
    from mrabs_ctrl.magnetic.summary import brake_mass, fluid_density, heat_capacity

    mr = load_design("motorcycle").brakes[0].mr
    m = mr.magnetic
    p = brake_mass(mr)
    annulus = math.pi * (0.11**2 - 0.05**2)
    assert p.discs == pytest.approx(7 * 0.002 * annulus * 7870, rel=1e-12)
    assert p.fluid == pytest.approx(8 * 0.001 * annulus * fluid_density(0.32), rel=1e-12)
    r_out = m.housing_inner_radius + m.housing_thickness
    plates = 2 * m.plate_thickness * math.pi * (r_out**2 - 0.05**2)
    wall = math.pi * (r_out**2 - m.housing_inner_radius**2) * (8 * 0.001 + 7 * 0.002)
    assert p.steel == pytest.approx((plates + wall) * 7870, rel=1e-12)
    assert p.total == pytest.approx(p.discs + p.steel + p.fluid + p.copper, rel=1e-15)
    assert 2950 <= fluid_density(0.32) <= 3150  # LORD MRF-132DG: 2.95-3.15 g/cm^3
    # heat capacity between all-copper (385) and all-oil (1909 J/(kg K)) bounds
    assert 385 * p.total < heat_capacity(mr) < 1909 * p.total
