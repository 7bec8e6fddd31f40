"""Fuzzy controller tuning on the linear model, the on-disk surface cache, the closed loop."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from mrabs_ctrl import make_controller, simulate
from mrabs_ctrl.controllers.fuzzy import cache as fuzzy_cache
from mrabs_ctrl.controllers.fuzzy import design as fuzzy_design
from mrabs_ctrl.controllers.fuzzy.rules import RULE_TABLE, term_centroids
from mrabs_ctrl.controllers.fuzzy.surface import compile_surface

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
    # small signal: K_I = Ku s_e Ke, K_P = Ku s_de Kde, integral zero at w_c / 2.5
    assert rec.k_i[0] == pytest.approx(rec.ku[0] * s_e * rec.ke[0], rel=1e-12)
    assert rec.k_p[0] == pytest.approx(rec.ku[0] * s_de * rec.kde[0], rel=1e-12)
    assert rec.k_i[0] / rec.k_p[0] == pytest.approx(rec.crossover / 2.5, rel=1e-12)
    # unit loop gain at the PID's crossover on the linear model
    loop = rec.loop(qc)
    assert abs(complex(np.squeeze(loop(1j * rec.crossover)))) == pytest.approx(1.0, rel=1e-9)
    assert rec.margins[0].closed_loop_stable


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
