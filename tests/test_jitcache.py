"""The JIT cache folder follows the kernel sources (no stale compiled physics)."""

from __future__ import annotations

import numba

import mrabs_ctrl  # noqa: F401 - configures the cache
from mrabs_ctrl import _jitcache


def test_cache_dir_is_keyed_by_the_kernel_sources():
    tag = f"numba-{_jitcache.source_hash()}"
    assert numba.config.CACHE_DIR.endswith(tag)


def test_hash_changes_with_a_kernel_source(tmp_path, monkeypatch):
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "k.py").write_text("import numba\nX = 1\n")
    (pkg / "cli.py").write_text("X = 1\n")
    monkeypatch.setattr(_jitcache, "_PACKAGE_DIR", pkg)
    h1 = _jitcache.source_hash()
    (pkg / "cli.py").write_text("X = 2\n")  # not a kernel module: same cache
    assert _jitcache.source_hash() == h1
    (pkg / "k.py").write_text("import numba\nX = 2\n")
    assert _jitcache.source_hash() != h1


def test_user_cache_dir_is_respected(tmp_path, monkeypatch):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    old = numba.config.CACHE_DIR
    try:
        folder = _jitcache.configure()
        assert folder.parent == tmp_path
        assert numba.config.CACHE_DIR == str(folder)
    finally:
        numba.config.CACHE_DIR = old
