"""Fuzzy controller tuning on the linear model, the on-disk surface cache, the closed loop."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap

import control
import numpy as np
import pytest

from _margins import check_margins, is_stable
from mrabs_ctrl import make_controller, simulate
from mrabs_ctrl.analysis.loops import margins
from mrabs_ctrl.controllers.defaults import DELAY_ORDER, SAMPLE_TIME
from mrabs_ctrl.controllers.fuzzy import cache as fuzzy_cache
from mrabs_ctrl.controllers.fuzzy import design as fuzzy_design
from mrabs_ctrl.controllers.fuzzy import fuzzy_from_design
from mrabs_ctrl.controllers.fuzzy.rules import RULE_TABLE, term_centroids
from mrabs_ctrl.controllers.fuzzy.surface import compile_surface
from mrabs_ctrl.linear.wheel_plant import wheel_plant

COARSE = 25
"""Grid of the cache tests [-]: (25 - 1) is a multiple of 6, so the term vertices lie on it;
the cache code path is the same as for the 97-point default, at 1/15 of the skfuzzy cost."""


@pytest.fixture(scope="module")
def fresh():
    """A coarse surface compiled by scikit-fuzzy in this process (no disk cache)."""
    return compile_surface(n_grid=COARSE)


@pytest.fixture(scope="module")
def default_surface():
    """The default 97-point surface, through the (verified) disk cache."""
    return fuzzy_cache.load_surface()


def test_tuning_rule_gives_finite_positive_gains(qc, default_surface):
    rec = fuzzy_design.design_fuzzy(qc, surface=default_surface)
    for key in ("ke", "kde", "ku", "k_p", "k_i"):
        vals = np.asarray(getattr(rec, key))
        assert np.all(np.isfinite(vals)) and np.all(vals > 0), key
    s_e, s_de = rec.slopes
    lam = rec.slip_ref[0]
    assert rec.ke[0] == pytest.approx(1.0 / (1.0 - lam), rel=1e-12)
    # small signal: K_I = Ku s_e Ke, K_P = Ku s_de Kde, integral zero at w_c / 2.5 (the
    # nominal ratio suffices on the quarter car)
    assert rec.k_i[0] == pytest.approx(rec.ku[0] * s_e * rec.ke[0], rel=1e-12)
    assert rec.k_p[0] == pytest.approx(rec.ku[0] * s_de * rec.kde[0], rel=1e-12)
    assert rec.integral_ratio == (fuzzy_design.INTEGRAL_RATIO,)
    assert rec.k_i[0] / rec.k_p[0] == pytest.approx(rec.crossover[0] / 2.5, rel=1e-12)
    # unit loop gain at the wheel's crossover on the linear model
    loop = rec.loop(qc)
    assert abs(complex(np.squeeze(loop(1j * rec.crossover[0])))) == pytest.approx(1.0, rel=1e-9)
    assert rec.margins[0].closed_loop_stable


def plant(design, rec, w):
    """The command -> slip plant at the record's design point (as :meth:`FuzzyDesign.loop`)."""
    return wheel_plant(
        design, w, speed=rec.speed, slip=rec.slip_ref[w], road=rec.road, delay=0.5 * SAMPLE_TIME,
        delay_order=DELAY_ORDER,
    ).tf  # fmt: skip


def test_motorcycle_dry_asphalt_each_wheel_its_own_crossover(mc, default_surface):
    """On dry asphalt the motorcycle's rear wheel, unloaded by the pitch, has an open-loop
    unstable slip pole at its design point; with the integral zero at w_c / 2.5 no
    crossover gives it PM 45 deg. Each wheel gets its own crossover and, where needed, an
    integral zero further below it: both loops then meet the floor, checked on the loop
    itself by an independent root search (tests/_margins.py), and each crossover is the
    fastest: 5 % faster misses the floor."""
    rec = fuzzy_design.design_fuzzy(mc, road="asphalt_dry", surface=default_surface)
    floor = (fuzzy_design.PM_FLOOR, fuzzy_design.GM_FLOOR_DB)
    assert rec.integral_ratio[0] == fuzzy_design.INTEGRAL_RATIO  # front: nominal
    assert rec.integral_ratio[1] > fuzzy_design.INTEGRAL_RATIO  # rear: needs more phase
    assert rec.crossover[1] < rec.crossover[0]
    s = control.tf("s")
    for w in range(2):
        loop = rec.loop(mc, w)
        assert rec.margins[w].meets(*floor)
        ind = check_margins(loop, rec.margins[w])
        assert is_stable(ind.closed_loop_poles) and np.all(ind.pm >= floor[0] - 1e-6)
        wc, alpha = rec.crossover[w], rec.integral_ratio[w]
        assert rec.k_i[w] / rec.k_p[w] == pytest.approx(wc / alpha, rel=1e-12)
        assert abs(complex(np.squeeze(loop(1j * wc)))) == pytest.approx(1.0, rel=1e-9)
        # the same tuning rule 5 % faster misses the floor
        pl = plant(mc, rec, w)
        mag = abs(complex(np.squeeze(pl(1j * 1.05 * wc))))
        k_p = 1.0 / (mag * abs(1.0 + 1.0 / (1j * alpha)))
        assert not margins((k_p + k_p * 1.05 * wc / alpha / s) * pl).meets(*floor)
    # a ratio below the one chosen for the rear cannot meet the floor at any crossover
    # (the PI's phase lag at crossover, atan(1 / alpha), is what the unstable pole leaves)
    rear = plant(mc, rec, 1)
    below = fuzzy_design.INTEGRAL_RATIOS[
        fuzzy_design.INTEGRAL_RATIOS.index(rec.integral_ratio[1]) - 1
    ]
    for wc in np.geomspace(0.1, 100.0, 25):
        mag = abs(complex(np.squeeze(rear(1j * wc))))
        k_p = 1.0 / (mag * abs(1.0 + 1.0 / (1j * below)))
        assert not margins((k_p + k_p * wc / below / s) * rear).meets(*floor)
    # it builds (the registry's factory is fuzzy_from_design(design_fuzzy(...)), which
    # raised DesignError here while one crossover served both wheels)
    assert fuzzy_from_design(mc, rec, default_surface).gains.shape[0] == 2


def test_surface_slopes_at_origin(default_surface):
    s_e, s_de = fuzzy_design.surface_slopes(default_surface)
    assert s_e == pytest.approx(s_de, rel=1e-9)  # the diagonal table is symmetric in e, de
    assert 1.0 < s_e < 2.0


def test_cached_surface_equals_fresh_compile(fresh, cache_dir):
    surf = fuzzy_cache.load_surface(n_grid=COARSE)
    path = fuzzy_cache.cache_path(n_grid=COARSE)
    assert path is not None and path.is_file() and path.parent == cache_dir
    key = fuzzy_cache.surface_key(n_grid=COARSE)
    from_disk = fuzzy_cache._read(path, RULE_TABLE, COARSE, key)
    assert from_disk is not None
    assert np.max(np.abs(from_disk.values - fresh.values)) <= 1e-9
    assert np.max(np.abs(surf.values - fresh.values)) <= 1e-9


def test_vertex_check_matches_skfuzzy(fresh):
    # the cache's skfuzzy-free check: at term vertices the output is the term centroid
    step = (fresh.shape[0] - 1) // 6
    expected = term_centroids()[np.asarray(RULE_TABLE)]
    np.testing.assert_allclose(fresh.values[::step, ::step], expected, atol=1e-12)


def test_corrupt_or_stale_cache_is_recompiled(fresh, tmp_path, monkeypatch):
    monkeypatch.setenv(fuzzy_cache.CACHE_ENV, str(tmp_path))
    path = fuzzy_cache.cache_path(n_grid=COARSE)
    path.write_bytes(b"not an npz file")
    key = fuzzy_cache.surface_key(n_grid=COARSE)
    assert fuzzy_cache._read(path, RULE_TABLE, COARSE, key) is None
    surf = fuzzy_cache.load_surface(n_grid=COARSE)
    np.testing.assert_array_equal(surf.values, fresh.values)
    assert fuzzy_cache._read(path, RULE_TABLE, COARSE, key) is not None  # rewritten
    # a file whose values were tampered with fails its checksum
    data = dict(np.load(path))
    data["values"] = data["values"] + 1e-3
    np.savez(path, **data)
    assert fuzzy_cache._read(path, RULE_TABLE, COARSE, key) is None
    assert fuzzy_cache._read(path, RULE_TABLE, COARSE, "0" * 64) is None


def test_empty_cache_env_disables_disk(monkeypatch, tmp_path):
    monkeypatch.setenv(fuzzy_cache.CACHE_ENV, "")
    assert fuzzy_cache.cache_dir() is None and fuzzy_cache.cache_path() is None
    fuzzy_cache.load_surface(n_grid=COARSE)
    assert not list(tmp_path.iterdir())


@pytest.mark.slow  # a fresh interpreter (~5 s); the cache itself: test_cached_surface_...
def test_registry_factory_on_a_warm_cache_needs_no_skfuzzy(cache_dir):
    fuzzy_cache.load_surface()  # warm the cache folder
    code = textwrap.dedent(
        """
        import sys
        from mrabs_ctrl import load_design, make_controller
        c = make_controller("fuzzy", load_design("quarter_car"), road="asphalt_dry")
        assert c.name == "fuzzy" and c.gains.shape[0] == 1
        print("skfuzzy" in sys.modules)
        """
    )
    env = dict(os.environ, **{fuzzy_cache.CACHE_ENV: str(cache_dir)})
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
    )
    assert out.stdout.strip() == "False"


def test_quarter_car_stop_from_100_kmh(qc):
    ctl = make_controller("fuzzy", qc, road="asphalt_dry")
    res = simulate(qc, ctl, road="asphalt_dry", ramp_time=0.0)
    m = res.metrics
    # the derived coil (lag ~0.16 s, 5 % torque above the lock torque at i_max) caps it:
    # measured 0.8707; the fast-actuator oracle and the bars are in test_closed_loop.py
    assert m["stopped"] and m["efficiency"] >= 0.8707 - 0.01
    assert m["lock_time"] == 0.0
    i_max = qc.brakes[0].mr.driver.i_max
    assert np.all((res.i_cmd >= 0.0) & (res.i_cmd <= i_max))
    ramped = simulate(qc, ctl, road="asphalt_dry").metrics  # default 0.2 s demand ramp
    # measured 0.8154 with the ramp (fast oracle 0.9327)
    assert ramped["efficiency"] >= 0.8154 - 0.01 and ramped["lock_time"] == 0.0
    assert ramped["efficiency"] <= m["efficiency"]  # the ramp only delays the brake
