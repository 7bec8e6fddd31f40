"""Tests for the fuzzy (Mamdani) slip controller and its compiled lookup surface."""

from __future__ import annotations

import functools
import warnings

import numpy as np
import pytest

from conftest import meas as _meas
from mrabs_ctrl.controllers import fuzzy
from mrabs_ctrl.controllers.fuzzy import (
    RULE_TABLE,
    TERMS,
    compile_surface,
    evaluate_skfuzzy,
    fuzzy_controller,
    rule_table_from_rows,
    rule_table_to_rows,
    surface_lookup,
)
from mrabs_ctrl.controllers.fuzzy.cache import load_surface

OUTPUT_RANGE = 2.0  # du lives on [-1, 1]
DT = 1e-3  # control sample time [s]
KE, KDE, KU = 10.0, 0.01, 200.0  # [1/slip], [s/slip], [A/s]


@pytest.fixture(scope="module")
def surface() -> fuzzy.FuzzySurface:
    """The default surface through the disk cache (verified on load; compared with
    scikit-fuzzy itself below, and the cache with a fresh compile in test_fuzzy_design)."""
    return load_surface()


@pytest.fixture(scope="module")
def ctl(surface: fuzzy.FuzzySurface):
    return fuzzy_controller(surface, KE, KDE, KU, n_wheels=1)


meas = functools.partial(_meas, v=0.0, demand=5.0, i_max=0.0)


# --- surface ----------------------------------------------------------------------------------
def test_surface_matches_skfuzzy_within_one_percent(surface):
    rng = np.random.default_rng(20240611)
    e, de = rng.uniform(-1.0, 1.0, (2, 300))  # skfuzzy costs ~1 ms a point
    reference = evaluate_skfuzzy(e, de)
    deviation = np.max(np.abs(surface(e, de) - reference))
    assert deviation <= 0.01 * OUTPUT_RANGE


def test_surface_at_term_vertices_is_output_term_centroid(surface):
    # at a vertex (c_i, c_j) exactly one rule fires, with strength 1: the output is the
    # centroid of the consequent triangle -- its centre, or +-8/9 for the half triangles
    # at the universe edge (centroid of the triangle 2/3..1 peaked at 1)
    centers = np.linspace(-1.0, 1.0, 7)
    expected_of_term = centers.copy()
    expected_of_term[0], expected_of_term[-1] = -8.0 / 9.0, 8.0 / 9.0
    e, de = np.meshgrid(centers, centers, indexing="ij")
    expected = expected_of_term[np.asarray(RULE_TABLE)]
    np.testing.assert_allclose(evaluate_skfuzzy(e, de), expected, atol=1e-9)
    np.testing.assert_allclose(surface(e, de), expected, atol=1e-9)


def test_surface_odd_symmetric_and_zero_at_origin(surface):
    v = surface.values
    assert np.max(np.abs(v + v[::-1, ::-1])) <= 1e-9 * OUTPUT_RANGE
    rng = np.random.default_rng(3)
    e, de = rng.uniform(-1.0, 1.0, (2, 500))
    assert np.max(np.abs(surface(-e, -de) + surface(e, de))) <= 1e-9 * OUTPUT_RANGE
    assert abs(float(surface(0.0, 0.0))) <= 1e-12


def test_surface_monotone_in_error_along_zero_rate(surface):
    e = np.linspace(-1.0, 1.0, 2001)
    u = surface(e, np.zeros_like(e))
    assert np.all(np.diff(u) >= -1e-12)
    assert u[0] < -0.8 and u[-1] > 0.8


def test_lookup_saturates_inputs_and_propagates_nan(surface):
    v = surface.values
    assert surface_lookup(v, -1.0, 1.0, -1.0, 1.0, 7.0, -3.0) == surface_lookup(
        v, -1.0, 1.0, -1.0, 1.0, 1.0, -1.0
    )
    assert np.isnan(surface_lookup(v, -1.0, 1.0, -1.0, 1.0, np.nan, 0.0))


def test_compile_is_cached():
    coarse = compile_surface(n_grid=13)
    assert compile_surface(n_grid=13) is coarse
    assert compile_surface([list(r) for r in RULE_TABLE], n_grid=13) is coarse


def test_skfuzzy_deprecation_warning_silenced_locally():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        evaluate_skfuzzy(np.array([0.2]), np.array([-0.1]))
    assert not [w for w in caught if issubclass(w.category, DeprecationWarning)]


# --- rule table ---------------------------------------------------------------------------------
def test_rule_table_rows_round_trip():
    rows = rule_table_to_rows(RULE_TABLE)
    assert len(rows) == 7
    assert rows[3] == "NB NM NS ZE PS PM PB"
    assert rule_table_from_rows(rows) == RULE_TABLE
    custom = ["NB NB NB NM NS NS ZE"] * 7
    assert rule_table_from_rows(custom)[0] == (0, 0, 0, 1, 2, 2, 3)
    assert rule_table_to_rows(rule_table_from_rows(custom)) == custom


@pytest.mark.parametrize(
    ("rows", "match"),
    [
        (["NB NB NB NB NM NS ZE"] * 2 + ["NB NB XX NS ZE PS PM"] + ["ZE"] * 4, "row 2.*'XX'"),
        (["NB NB NB NB NM NS ZE"] * 4 + ["NM NS ZE PS PM PB"] + ["ZE"] * 2, "row 4.*6 terms"),
        (["NB NB NB NB NM NS ZE"] * 6, "6 rows"),
        ("NB NB NB NB NM NS ZE", "list of 7 strings"),
    ],
)
def test_bad_rule_rows_raise(rows, match):
    with pytest.raises(ValueError, match=match):
        rule_table_from_rows(rows)


def test_bad_rule_table_indices_raise():
    bad = [list(r) for r in RULE_TABLE]
    bad[1][5] = 7
    with pytest.raises(ValueError, match=r"\[1\]\[5\]"):
        compile_surface(bad)
    with pytest.raises(ValueError, match="shape"):
        compile_surface([[0] * 7] * 6)


# --- kernel through Controller.step ---------------------------------------------------------------
def test_slip_below_reference_increases_command(ctl):
    state = ctl.init()
    u1, state = ctl.step(state, meas(0.05, first=1.0))
    u2, state = ctl.step(state, meas(0.05))
    assert 2.0 < u1 < u2 <= 2.0 + 2 * KU * DT


def test_slip_above_reference_decreases_command(ctl):
    state = ctl.init()
    u1, state = ctl.step(state, meas(0.3, first=1.0))
    u2, state = ctl.step(state, meas(0.3))
    assert 2.0 - 2 * KU * DT <= u2 < u1 < 2.0


def test_bumpless_first_sample_starts_from_measured_current(ctl):
    # state left over from an earlier stop must not leak into the first sample
    stale = ctl.init()
    stale[0] = [-0.5, 4.9, 1.0]
    u, state = ctl.step(stale, meas(0.1, current=1.3, first=1.0))
    assert u == pytest.approx(1.3, abs=1e-12)  # e = 0, de = 0 -> F = 0: no jump
    np.testing.assert_allclose(state[0], [0.0, 1.3, 1.0], atol=1e-12)
    u, _ = ctl.step(ctl.init(), meas(0.08, current=1.3, first=1.0))
    assert 1.3 < u <= 1.3 + KU * DT


def test_zero_error_holds_command(ctl):
    state = ctl.init()
    u, state = ctl.step(state, meas(0.1, current=2.5, first=1.0))
    for _ in range(10):
        u, state = ctl.step(state, meas(0.1, current=0.0))
    assert u == pytest.approx(2.5, abs=1e-12)


def test_command_clipped_to_demand_without_windup(ctl):
    state = ctl.init()
    u, state = ctl.step(state, meas(0.0, current=4.9, demand=5.0, first=1.0))
    for _ in range(200):
        u, state = ctl.step(state, meas(0.0, demand=5.0))
        assert 0.0 <= u <= 5.0
    assert u == 5.0
    assert state[0, 1] == 5.0  # the stored command never leaves the actuator range
    # anti-windup: the first sample with slip too high already lowers the command
    u, state = ctl.step(state, meas(0.5, demand=5.0))
    assert u < 5.0
    for _ in range(200):
        u, state = ctl.step(state, meas(0.9, demand=5.0))
        assert 0.0 <= u <= 5.0
    assert u == 0.0


def test_inactive_returns_demand_and_tracks_it(ctl):
    state = ctl.init()
    u, state = ctl.step(state, meas(0.5, demand=3.7, active=0.0))
    assert u == 3.7
    assert state[0, 1] == 3.7


def test_per_wheel_gains(surface):
    c2 = fuzzy_controller(surface, KE, [KDE, KDE], [KU, 2 * KU], n_wheels=2)
    assert c2.gains.shape == (2, fuzzy.N_HEADER + surface.values.size)
    assert c2.info["ku"] == [KU, 2 * KU]
    assert c2.info["grid"] == surface.shape
    m = meas(0.05, first=1.0)
    u0, _ = c2.step(c2.init(), m, wheel=0)
    u1, _ = c2.step(c2.init(), m, wheel=1)
    assert u1 - 2.0 == pytest.approx(2 * (u0 - 2.0), rel=1e-12)


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"ke": -1.0}, "ke must be finite and > 0"),
        ({"ku": [1.0, 2.0, 3.0]}, "ku must be a float or a sequence of 2"),
        ({"kde": float("nan")}, "kde must be finite"),
    ],
)
def test_bad_gains_raise(surface, kw, match):
    args = {"ke": KE, "kde": KDE, "ku": KU} | kw
    with pytest.raises(ValueError, match=match):
        fuzzy_controller(surface, n_wheels=2, **args)


def test_terms_constant():
    assert TERMS == ("NB", "NM", "NS", "ZE", "PS", "PM", "PB")


# --- the lead (1 + T_a s) on the integrated current -----------------------------------------------
def test_lead_is_the_lag_times_the_integrated_rate(surface):
    """Command = i_d + T_a di_d/dt (exactly, sample by sample): with a constant T_a the
    command leads the integrated current by T_a times its increment per sample, and a
    zero lead gives back the plain incremental law."""
    lead = 0.15  # [s]
    c = fuzzy_controller(surface, KE, KDE, KU, n_wheels=1, lead=lead)
    plain = fuzzy_controller(surface, KE, KDE, KU, n_wheels=1)
    s, p = c.init(), plain.init()
    rng = np.random.default_rng(11)
    for k, slip in enumerate(rng.uniform(0.0, 0.3, 40)):
        m = meas(float(slip), first=1.0 if k == 0 else 0.0)
        i_before = s[0, 1]
        u, s = c.step(s, m)
        u0, p = plain.step(p, m)
        assert s[0, 1] == pytest.approx(p[0, 1], abs=1e-12)  # same integrated current
        assert u0 == pytest.approx(p[0, 1], abs=1e-12)
        if k > 0:
            want = s[0, 1] + lead * (s[0, 1] - i_before) / DT
            assert u == pytest.approx(min(max(want, 0.0), 5.0), abs=1e-9)


def test_lead_table_is_read_at_the_integrated_current(surface):
    """A lead table ``T_a(i)`` on [0, lead_top] is interpolated linearly at i_d."""
    table = np.linspace(0.3, 0.1, fuzzy.N_LEAD)[None, :]  # [s], falling with current
    c = fuzzy_controller(surface, KE, KDE, KU, n_wheels=1, lead=table, lead_top=5.0)
    s = c.init()
    _, s = c.step(s, meas(0.1, current=2.5, first=1.0))  # e = 0: i_d = 2.5, no move
    i_before = s[0, 1]
    u, s = c.step(s, meas(0.098))
    t_a = float(np.interp(s[0, 1], np.linspace(0.0, 5.0, fuzzy.N_LEAD), table[0]))
    want = s[0, 1] + t_a * (s[0, 1] - i_before) / DT
    assert u == pytest.approx(min(want, 5.0), abs=1e-9)  # clipped to the demand
    assert u > s[0, 1] > i_before  # slip too low: both rise, the command first


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"lead": -0.1}, "lead must be finite and >= 0"),
        ({"lead": np.zeros((2, 3))}, "lead table must have shape"),
        ({"lead_top": 0.0}, "lead_top must be finite and > 0"),
    ],
)
def test_bad_lead_raises(surface, kw, match):
    with pytest.raises(ValueError, match=match):
        fuzzy_controller(surface, KE, KDE, KU, n_wheels=2, **kw)
