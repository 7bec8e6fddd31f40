"""Where numba caches the toolbox's compiled kernels, keyed by the package's source.

numba's on-disk cache checks only the source file of the cached function itself. The
compiled plant step inlines kernels from several modules (friction, brake, vehicle), so an
edit to ``tyre.py`` would leave a stale ``run_stop`` in the cache and silently run the old
physics. Keying the cache folder by a hash of the package's kernel sources makes any edit
of them (or an upgrade) start from a fresh cache.

:func:`configure` must run before the first ``@njit(cache=True)`` decorator of the package
executes; ``mrabs_ctrl/__init__.py`` calls it first thing. A ``NUMBA_CACHE_DIR`` set by the
user is respected (the hash becomes a sub-folder of it).
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

__all__ = ["configure", "source_hash"]

_PACKAGE_DIR = Path(__file__).resolve().parent


def source_hash() -> str:
    """Short SHA-256 of the package's kernel sources (names and contents).

    Every ``*.py`` file that imports numba counts: those are the files whose compiled
    code can end up inside another file's cached function.
    """
    h = hashlib.sha256()
    for path in sorted(_PACKAGE_DIR.rglob("*.py")):
        text = path.read_bytes()
        if b"numba" not in text or path.name == "_jitcache.py":
            continue
        h.update(str(path.relative_to(_PACKAGE_DIR)).encode())
        h.update(text)
    return h.hexdigest()[:16]


def _writable(folder: Path) -> bool:
    try:
        folder.mkdir(parents=True, exist_ok=True)
        probe = folder / ".write-test"
        probe.write_bytes(b"")
        probe.unlink()
        return True
    except OSError:
        return False


def configure() -> Path:
    """Point numba's cache at a folder keyed by :func:`source_hash`; return the folder."""
    import numba

    tag = f"numba-{source_hash()}"
    user = os.environ.get("NUMBA_CACHE_DIR")
    candidates = [Path(user) / tag] if user else []
    candidates += [
        _PACKAGE_DIR / "__pycache__" / tag,
        Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "mrabs_ctrl" / tag,
    ]
    for folder in candidates:
        if _writable(folder):
            numba.config.CACHE_DIR = str(folder)
            return folder
    return Path(numba.config.CACHE_DIR or "")  # pragma: no cover - nothing writable
