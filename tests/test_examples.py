"""Every ``examples/*.py`` runs to the end with a short horizon and writes its figures.

Examples read ``MRABS_EXAMPLE_OUT`` (the folder for their output files) and
``MRABS_EXAMPLE_SHORT=1`` (shorten horizons and sweeps so the suite stays fast).
"""

from __future__ import annotations

import runpy
from pathlib import Path

import matplotlib
import pytest

matplotlib.use("Agg")

EXAMPLES = sorted((Path(__file__).resolve().parents[1] / "examples").glob("*.py"))


def test_examples_exist() -> None:
    assert EXAMPLES, "no examples/*.py found"


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.name for p in EXAMPLES])
def test_example_runs_and_writes_output(
    path: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "out"
    out.mkdir()
    work = tmp_path / "cwd"  # an example that writes beside itself writes here, not in the repo
    work.mkdir()
    monkeypatch.setenv("MRABS_EXAMPLE_OUT", str(out))
    monkeypatch.setenv("MRABS_EXAMPLE_SHORT", "1")
    monkeypatch.setenv("MPLBACKEND", "Agg")
    monkeypatch.chdir(work)
    try:
        runpy.run_path(str(path), run_name="__main__")
    finally:
        import matplotlib.pyplot as plt

        plt.close("all")
    written = [p for p in out.rglob("*") if p.is_file()]
    assert written, f"{path.name} wrote nothing into MRABS_EXAMPLE_OUT"
    assert all(p.stat().st_size > 0 for p in written), "empty output file"
