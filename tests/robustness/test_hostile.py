"""Hostile inputs to every command: each is refused in one line naming the value and the way
out (exit 1), leaves no output, and replaces no input."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from powerfit.core.maps import OccupancyMap, save_map
from tests.export.test_export import model_doc

#: ``powerfit ARGS`` run in this process (the ``powerfit_here`` fixture): (exit code, stderr)
Cli = Callable[..., tuple[int, str]]

DATA = Path(__file__).resolve().parents[2] / "data"


def _refused(rc: int, err: str, *words: str) -> None:
    assert rc == 1 and "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert all(w in err for w in words), err


@pytest.mark.parametrize(("topic", "said"), [
    ("cmd_vel=/scan", "/scan carries sensor_msgs/msg/LaserScan, the cmd_vel role needs"),
    ("imu=/scan", "the imu role needs sensor_msgs/msg/Imu"),
    ("joint_states=/scan", "the joint_states role needs"),
    ("current=/odom", "--topic current=/odom carries nav_msgs/msg/Odometry; it needs a std_msgs number"),
])
def test_a_topic_of_the_wrong_type_is_refused(tmp_path: Path, powerfit_here: Cli, topic: str,
                                              said: str) -> None:
    rc, err = powerfit_here("ingest", str(DATA / "sample_ros1.bag"), "-o", "t.parquet", "--topic", topic)
    _refused(rc, err, said)
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("args", [
    ["simulate", "teleop", "-o", "s.bag", "--minutes", "0.1", "--start-time", "2.2e9"],     # past a bag's 2038
    ["plan", "thesis_config1", "--start", "0,0", "--goal", "1.8,1.8", "-o", "p.csv", "--spacing", "1e-9"],
    ["nav", "-o", "r", "--start", "1e300,0,0"],
    ["nav", "-o", "r", "--goal", "0,-1e7"],
])
def test_values_beyond_reason_are_refused(tmp_path: Path, powerfit_here: Cli, args: list[str]) -> None:
    rc, err = powerfit_here(*args)
    _refused(rc, err)
    assert not list(tmp_path.iterdir()) and len(err) < 400


def test_a_corrupt_row_of_a_table_is_named_not_a_traceback(tmp_path: Path, powerfit_here: Cli) -> None:
    rng = np.random.default_rng(0)
    f = pd.DataFrame({"v_mps": rng.uniform(0, 0.2, 300), "omega_radps": rng.uniform(-1, 1, 300)})
    f["power_w"] = 6 + 8 * f["v_mps"]
    f.loc[3, "power_w"] = 1e300
    f.to_csv(tmp_path / "t.csv", index=False)
    rc, err = powerfit_here("fit", "t.csv", "-o", "m.json", "--budget", "2")
    _refused(rc, err, "power_w", "1e+300", "row 3")
    assert not (tmp_path / "m.json").exists()


def test_a_platform_file_or_a_maps_image_is_never_an_output(tmp_path: Path, powerfit_here: Cli) -> None:
    (tmp_path / "rb.yaml").write_text("name: my_bot\n")
    rc, err = powerfit_here("ingest", str(DATA / "sample_ros1.bag"), "-o", "rb.yaml", "--platform", "rb.yaml",
                            "--force")
    _refused(rc, err, "the output is an input")
    assert (tmp_path / "rb.yaml").read_text() == "name: my_bot\n"
    prob = np.zeros((40, 40))
    prob[[0, -1], :] = prob[:, [0, -1]] = 1.0
    save_map(OccupancyMap(prob, 0.05, (0.0, 0.0)), tmp_path / "room.yaml")
    image = (tmp_path / "room.pgm").read_bytes()
    rc, err = powerfit_here("plan", "room.yaml", "--start", "0.5,0.5", "--goal", "1.5,1.5", "-o", "room.pgm",
                            "--force")
    _refused(rc, err, "room.pgm", "the output is an input")
    assert (tmp_path / "room.pgm").read_bytes() == image


def test_a_map_far_out_a_deep_expression_and_a_binary_header_are_refused(tmp_path: Path, powerfit_here: Cli) -> None:
    save_map(OccupancyMap(np.zeros((20, 20)), 0.05, (0.0, 0.0)), tmp_path / "far.yaml")
    text = (tmp_path / "far.yaml").read_text().replace("- 0.0\n- 0.0\n- 0.0", "- 1.0e+308\n- 0.0\n- 0.0")
    (tmp_path / "far.yaml").write_text(text)
    rc, err = powerfit_here("plan", "far.yaml", "--start", "0.3,0.3", "--goal", "0.7,0.7", "-o", "p.csv")
    _refused(rc, err, "far.yaml", "origin", "within ±1e+06 m")
    doc = model_doc()
    doc["expression"] = " + ".join(["0.001*v_mps"] * 400) + " + 6"
    doc["front"][doc["selected"]]["expression"] = doc["expression"]
    (tmp_path / "deep.json").write_text(json.dumps(doc))
    rc, err = powerfit_here("export", "deep.json", "--to", "c", "-o", "deep.c")
    _refused(rc, err, "deep.json", "nested 402 levels deep (at most 300)")
    (tmp_path / "bad.csv").write_bytes(b"t,\xff\xfev\n0,1\n1,2\n")
    rc, err = powerfit_here("ingest", "bad.csv", "-o", "b.parquet")
    _refused(rc, err, "bad.csv", "not UTF-8")
    assert not {p.name for p in tmp_path.iterdir()} & {"p.csv", "deep.c", "deep.h", "b.parquet"}
