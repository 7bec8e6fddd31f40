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
    # the README's PID stop (motorcycle, wet asphalt) on the derived coil: measured 0.9239
    # (the same PID on a fast actuator of the same torque 0.9773: tests/test_closed_loop.py)
    assert res.metrics["lock_time"] == 0.0 and res.metrics["efficiency"] > 0.9239 - 0.01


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
