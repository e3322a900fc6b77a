"""`powerfit nav` on goals it cannot drive to: one line, exit 1, and the run folder kept, saying why.

A start or goal off the map or in an obstacle and a map whose free space does not connect them
are refused before the robot moves; a localizer that loses the robot stops it mid-run. In every
case the run folder holds the summary and the log (empty when nothing was driven)."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from powerfit.core.maps import OccupancyMap, save_map
from tests.clirun import here

#: ``powerfit ARGS`` run in this process (the ``powerfit_here`` fixture): (exit code, stderr)
Cli = Callable[..., tuple[int, str]]


@pytest.fixture
def split_room(tmp_path: Path) -> Path:
    """A 4 x 2 m room whose wall at x = 2 m runs from floor to ceiling: two halves, no door."""
    prob = np.zeros((40, 80))
    prob[[0, -1], :] = prob[:, [0, -1]] = 1.0
    prob[:, 39:41] = 1.0
    save_map(OccupancyMap(prob, 0.05, (0.0, 0.0)), tmp_path / "split.yaml")
    return tmp_path / "split.yaml"


@pytest.mark.parametrize(("start", "goal", "said"), [
    ("0.5,1.0", "3.5,1.0", "does not connect them"),       # either side of the wall
    ("0.5,1.0", "9.0,1.0", "goal (9.000, 1.000) is outside the map"),
    ("2.0,1.0", "1.0,1.0", "start (2.000, 1.000) is in an obstacle"),
    ("0.5,1.0", "0.5,0.02", "goal (0.500, 0.020) is in an obstacle"),
])
def test_a_goal_without_a_path_is_refused_and_kept(tmp_path: Path, powerfit_here: Cli, split_room: Path,
                                                   start: str, goal: str, said: str) -> None:
    rc, err = powerfit_here("nav", "-o", "run", "--world", str(split_room), "--start", start,
                            "--goal", goal, "--profile", "fast")
    assert rc == 1 and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1 and said in err and "nothing was driven" in err, err
    s = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert (s["status"], s["success"], s["time_s"], s["energy_j"]) == ("no_path", False, 0.0, 0.0)
    assert said in s["error"] and s["judged_by"] == "nothing driven"
    log = pd.read_parquet(tmp_path / "run" / "log.parquet")
    assert len(log) == 0 and {"t_s", "x", "true_x", "v_mps", "solver_status"} <= set(log.columns)
    assert (tmp_path / "run" / "path.png").read_bytes()[:4] == b"\x89PNG"
    assert (tmp_path / "run" / "params.yaml").is_file()
    rc, err = powerfit_here("nav", "-o", "run", "--world", str(split_room), "--start", start, "--goal", goal)
    assert rc == 1 and "exists" not in err and said in err              # a refusal's folder does not block a retry
    assert json.loads((tmp_path / "run" / "summary.json").read_text())["status"] == "no_path"


def test_a_lost_robot_stops_and_its_run_is_kept(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                powerfit_here: Cli) -> None:
    """The localizer matched against a map without the room's walls (as a wrong map would be):
    the run ends `lost`, stopped, with one line and its folder."""
    import powerfit.mission as mission
    from powerfit.nav.localize import ScanLocalizer

    def blank_localizer(m: OccupancyMap, start, settings=None) -> ScanLocalizer:
        return ScanLocalizer(OccupancyMap(np.zeros(m.prob.shape), m.resolution_m, m.origin), start, settings=settings)

    monkeypatch.setattr(mission, "ScanLocalizer", blank_localizer)
    rc, err = powerfit_here("nav", "-o", "run", "--world", "open_room", "--goal", "1.2,0",
                            "--profile", "fast", "--no-power")
    assert rc == 1 and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1 and "localization lost" in err and "robot was stopped" in err, err
    assert err.count("stopped") == 1
    s = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert s["status"] == "lost" and not s["success"] and "localization lost" in s["error"]
    log = pd.read_parquet(tmp_path / "run" / "log.parquet")
    assert 0 < len(log) <= 20 and log["t_s"].iloc[-1] < 4.0          # 15 scans at 5 Hz, then stop


def test_trap_inputs_get_the_way_out(tmp_path: Path) -> None:
    """A map's image for --world, a heading in degrees, a misspelt --params key and a model saved
    over a file from a script: each refused in one line that names the way out."""
    import powerfit
    from powerfit.core.errors import OutputExistsError

    (tmp_path / "rooms.pgm").write_bytes(b"P5\n2 2\n255\n\x00\x00\x00\x00")
    (tmp_path / "rooms.yaml").write_text("image: rooms.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n"
                                         "occupied_thresh: 0.65\nfree_thresh: 0.196\nnegate: 0\n")
    r = here("nav", "-o", "run", "--world", "rooms.pgm", "--goal", "1,0", cwd=tmp_path)
    assert r.returncode == 1 and "pass the map_server YAML that names it" in r.stderr and "rooms.yaml" in r.stderr
    r = here("nav", "-o", "run", "--start", "1.5,3,90", cwd=tmp_path)
    assert r.returncode == 1 and "heading 90 is in radians" in r.stderr and "1.5,3,1.5708" in r.stderr
    (tmp_path / "p.yaml").write_text("navigation:\n  stal_s: 3\n")
    r = here("nav", "-o", "run", "--params", "p.yaml", cwd=tmp_path)
    assert r.returncode == 1 and "did you mean navigation.stall_s?" in r.stderr
    for run in (r,):
        assert len(run.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "run").exists()
    (tmp_path / "m.json").write_text("{}")
    est = powerfit.PowerRegressor.__new__(powerfit.PowerRegressor)
    from powerfit.model.modelfile import bundled_model, load_model

    est.model_ = load_model(bundled_model("turtlebot3_burger"))
    with pytest.raises(OutputExistsError, match="pass force=True"):
        est.save(tmp_path / "m.json")
