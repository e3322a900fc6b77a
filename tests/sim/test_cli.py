"""``powerfit simulate teleop`` and ``powerfit map build`` from the command line."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.clirun import here as run


def test_simulate_teleop_writes_a_bag(tmp_path: Path) -> None:
    r = run("simulate", "teleop", "-o", "s.bag", "--minutes", "0.2", "--seed", "4", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "s.bag").stat().st_size > 10_000
    assert "messages" in r.stdout


@pytest.mark.parametrize(("content", "needle"), [
    ("geometry: {mass_kg: -1}\n", "geometry.mass_kg = -1"),
    ("geometry: {mas_kg: 1}\n", "did you mean 'mass_kg'"),
    ("motors: {}\n", "did you mean 'motor'"),
    ("geometry: [1, 2\n", "not valid YAML"),
])
def test_bad_robot_file(tmp_path: Path, content: str, needle: str) -> None:
    (tmp_path / "robot.yaml").write_text(content)
    r = run("simulate", "teleop", "-o", "s.bag", "--minutes", "0.1", "--platform", "robot.yaml", cwd=tmp_path)
    assert r.returncode == 1
    assert needle in r.stderr and "robot.yaml" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr
    assert not (tmp_path / "s.bag").exists()


def test_bad_world_file(tmp_path: Path) -> None:
    (tmp_path / "w.yaml").write_text("obstacles:\n  - {type: circel, center: [1, 1], radius: 0.2}\n")
    r = run("simulate", "teleop", "-o", "s.bag", "--minutes", "0.1", "--world", "w.yaml", cwd=tmp_path)
    assert r.returncode == 1 and "did you mean 'circle'" in r.stderr
    r = run("simulate", "teleop", "-o", "s.bag", "--minutes", "0.1", "--world", "nowhere.yaml", cwd=tmp_path)
    assert r.returncode == 1 and "nowhere.yaml" in r.stderr and "bundled" in r.stderr


def test_map_build_from_world(tmp_path: Path) -> None:
    r = run("map", "build", "thesis_config1", "-o", "m.yaml", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "m.pgm").read_bytes().startswith(b"P5")
    r = run("map", "build", "thesis_config1", "-o", "m.yaml", cwd=tmp_path)
    assert r.returncode == 1 and "--force" in r.stderr
