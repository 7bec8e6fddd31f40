"""The README tells the truth: its Python session runs, its commands exist."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")


def test_python_session_runs():
    blocks = re.findall(r"```python\n(.*?)```", README, flags=re.S)
    assert blocks
    for code in blocks:
        namespace: dict = {}
        exec(compile(code, "README.md", "exec"), namespace)
    res = namespace["res"]
    # what the README says: without ABS the wheels lock, the PID designed on the linear model
    # keeps them turning and stops shorter, never beyond the ideal stop (efficiency <= 1)
    none = namespace["simulate"](namespace["bike"], "none", road="asphalt_wet", speed=27.8)
    assert none.metrics["lock_time"] > 0.0 and res.metrics["lock_time"] == 0.0
    assert res.metrics["stopping_distance"] < none.metrics["stopping_distance"]
    assert none.metrics["efficiency"] < res.metrics["efficiency"] <= 1.0


def test_setup_commands_match_the_project():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert "mrabs" in project["scripts"]
    assert "test" in project["optional-dependencies"]
    assert 'python -m pip install ".[test]" && python -m pytest' in README
    # every sub-command the README's table names is registered
    from mrabs_ctrl.cli import build_parser

    sub = next(a for a in build_parser()._actions if a.dest == "command")
    for cmd in re.findall(r"^\| `mrabs ([a-z-]+)", README, flags=re.M):
        assert cmd in sub.choices, cmd
