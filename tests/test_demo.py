"""``powerfit demo`` runs the pipeline end to end on the simulated TurtleBot3."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest


@pytest.mark.slow
def test_demo_end_to_end(tmp_path: Path) -> None:
    r = subprocess.run([sys.executable, "-m", "powerfit", "demo", "-o", "d", "--minutes", "1", "--fit-seconds", "6"],
                       cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    out = tmp_path / "d"
    for name in ("teleop.bag", "table.parquet", "table.png", "model.json", "fit.png", "power_model.py", "power.casadi", "report.md",
                 "nav_power/summary.json", "nav_no_power/path.png"):
        assert (out / name).stat().st_size > 0, name
    report = (out / "report.md").read_text()
    assert "MAPE" in report and "power_model.py" in report
    r = subprocess.run([sys.executable, "-m", "powerfit", "demo", "-o", "d", "--minutes", "1"], cwd=tmp_path,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 1 and "--force" in r.stderr
