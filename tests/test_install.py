"""A non-editable install carries what the commands need: the default model, the robot
descriptions and the worlds ship as package data."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_a_built_wheel_runs_nav_and_demo_outside_the_tree(tmp_path: Path) -> None:
    wheels, target, work = tmp_path / "wheels", tmp_path / "site", tmp_path / "work"
    work.mkdir()
    build = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w",
                            str(wheels), str(ROOT)], capture_output=True, text=True, timeout=300)
    assert build.returncode == 0, build.stderr
    wheel = next(wheels.glob("powerfit-*.whl"))
    inst = subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target", str(target),
                           str(wheel)], capture_output=True, text=True, timeout=300)
    assert inst.returncode == 0, inst.stderr
    env = {**os.environ, "PYTHONPATH": str(target)}       # the wheel's powerfit, not the checkout's

    def run(*args: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run([sys.executable, "-m", "powerfit", *args], cwd=work, env=env, capture_output=True,
                              text=True, timeout=600)

    where = subprocess.run([sys.executable, "-c", "import powerfit; print(powerfit.__file__)"], cwd=work, env=env,
                           capture_output=True, text=True)
    assert where.stdout.startswith(str(target)), where.stdout
    r = run("nav", "-o", "run", "--world", "thesis_config1")          # the bundled model and platform
    assert r.returncode == 0, r.stderr
    s = json.loads((work / "run" / "summary.json").read_text())
    assert s["success"] and s["power_term"] and s["model"].startswith(str(target)) and s["platform"] == "turtlebot3_burger"
    r = run("demo", "-o", "d", "--minutes", "1", "--fit-seconds", "5")
    assert r.returncode == 0, r.stderr
    assert (work / "d" / "report.md").stat().st_size > 0
