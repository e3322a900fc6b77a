"""The hostile probe's shape as a table (#38): for every loader and command, files an attacker or a
careless user writes, each refused in one line (exit 1, no traceback, no warning before it) that
names the file or option, echoes nothing long, and leaves no output behind.

Each case is (id, the files it writes, the command, the words its line must hold). A file's text
may hold ``{BOMB}`` (a "billion laughs" YAML document), ``{MODEL}`` (a valid model file, edited by
the case through ``MODEL_EDITS``) or raw bytes. The cases are fixed: CI runs the same ones every
time, beside the property-based fuzzing of :mod:`tests.robustness.test_fuzz`.
"""

from __future__ import annotations

import io
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pandas as pd
import pytest

from tests.export.test_export import model_doc

Cli = Callable[..., tuple[int, str]]

BOMB = "a: &a [x,x,x,x,x,x,x,x,x]\n" + "".join(
    f"{c}: &{c} [*{p},*{p},*{p},*{p},*{p},*{p},*{p},*{p},*{p}]\n" for p, c in zip("abcdefgh", "bcdefghi", strict=True))
RECIPE = """name: probe
platform: turtlebot3_burger
file: {delimiter: auto, header: true}
time: {column: time, unit: s}
signals:
  v: {column: linear_x, unit: m/s}
  omega: {column: angular_z, unit: rad/s}
  current: {column: current, unit: A}
  voltage: VOLTAGE
"""
LOG = "time,linear_x,angular_z,current,voltage\n" + "".join(f"{i * 0.1:.1f},0.1,0.2,1.0,12.0\n" for i in range(100))
PATH = "x,y\n0,0\n1,0\n"
BURGER = "turtlebot3_burger"


def _parquet(frame: pd.DataFrame) -> bytes:
    buf = io.BytesIO()
    frame.to_parquet(buf)
    return buf.getvalue()


RUN_LOG = _parquet(pd.DataFrame({"t_s": [0.0, 0.2, 0.4], "v_mps": [0.1] * 3, "omega_radps": [0.0] * 3}))


def recipe(voltage: str = "{column: voltage, unit: V}", unit: str = "m/s") -> str:
    return RECIPE.replace("VOLTAGE", voltage).replace("{column: linear_x, unit: m/s}",
                                                      f"{{column: linear_x, unit: {json.dumps(unit)}}}")


def model(**edits: Any) -> str:
    doc = model_doc()
    for key, value in edits.items():
        doc[key] = value
    return json.dumps(doc)


INGEST = ["ingest", "log.csv", "--recipe", "r.yaml", "-o", "t.parquet"]
NAV = ["nav", "-o", "run", "--params", "p.yaml"]

#: (id, files, command, words the one line holds)
CASES: list[tuple[str, dict[str, str | bytes], list[str], tuple[str, ...]]] = [
    # recipes
    ("recipe-unit-power", {"log.csv": LOG, "r.yaml": recipe(unit="9**9**9*m/s")}, INGEST,
     ("r.yaml", "signals.v: unit")),
    ("recipe-alias-bomb", {"log.csv": LOG, "r.yaml": BOMB}, INGEST, ("r.yaml", "aliases expand it")),
    ("recipe-nominal-1e308", {"log.csv": LOG, "r.yaml": recipe("{nominal: 1.0e308}")}, INGEST,
     ("r.yaml", "signals.voltage.nominal", "up to 1000 V")),
    ("recipe-nominal-zero", {"log.csv": LOG, "r.yaml": recipe("{nominal: 0}")}, INGEST, ("r.yaml", "nominal 0")),
    ("recipe-scale-zero", {"log.csv": LOG, "r.yaml": recipe("{column: voltage, unit: V, scale: 0}")}, INGEST,
     ("r.yaml", "scale 0")),
    ("recipe-not-utf8", {"log.csv": LOG, "r.yaml": b"name: \xff\xfe\n"}, INGEST, ("r.yaml", "not UTF-8")),
    # robot descriptions
    ("robot-alias-bomb", {"rb.yaml": BOMB}, ["predict", "p.csv", "--platform", "rb.yaml"], ("rb.yaml", "aliases")),
    ("robot-cells-fraction", {"rb.yaml": "name: x\nbattery:\n  cells_series: 2.5\n", "p.csv": PATH},
     ["predict", "p.csv", "--platform", "rb.yaml"], ("rb.yaml", "cells_series = 2.5")),
    ("robot-beams-fraction", {"rb.yaml": "name: x\nsensors:\n  lidar_beams: 2.5\n", "p.csv": PATH},
     ["predict", "p.csv", "--platform", "rb.yaml"], ("rb.yaml", "lidar_beams")),
    ("robot-capacity-tiny", {"rb.yaml": "name: x\nbattery:\n  capacity_ah: 1.0e-300\n", "p.csv": PATH},
     ["predict", "p.csv", "--platform", "rb.yaml"], ("rb.yaml", "capacity_ah")),
    ("robot-not-utf8", {"rb.yaml": b"name: \xff\n", "p.csv": PATH}, ["predict", "p.csv", "--platform", "rb.yaml"],
     ("rb.yaml", "not UTF-8")),
    # parameter files, and the options that share their ranges
    ("params-alias-bomb", {"p.yaml": BOMB}, NAV, ("p.yaml", "aliases")),
    ("params-period-1ns", {"p.yaml": "controller:\n  control_period_s: 1.0e-9\n"}, NAV,
     ("p.yaml", "control_period_s 1e-09", "[0.01, 10] s")),
    ("params-dt-1ns", {"p.yaml": "controller:\n  dt_s: 1e-9\n"}, NAV, ("p.yaml", "dt_s 1e-09")),
    ("params-period-negative", {"p.yaml": "navigation:\n  control_period_s: -0.2\n"}, NAV,
     ("p.yaml", "control_period_s -0.2")),
    ("params-stall-negative", {"p.yaml": "navigation:\n  stall_s: -1\n"}, NAV, ("p.yaml", "stall_s -1.0")),
    ("params-lost-scans-zero", {"p.yaml": "localization:\n  lost_scans: 0\n"}, NAV, ("p.yaml", "lost_scans 0")),
    ("params-max-points-zero", {"p.yaml": "localization:\n  max_points: 0\n"}, NAV, ("p.yaml", "max_points 0")),
    ("params-accel-zero", {"p.yaml": "controller:\n  accel_max_mps2: 0\n"}, NAV, ("p.yaml", "accel_max_mps2 0.0")),
    ("params-weight-negative", {"p.yaml": "controller:\n  w_goal: -1\n"}, NAV, ("p.yaml", "w_goal -1.0")),
    ("params-not-utf8", {"p.yaml": b"controller:\n  w_goal: \xff\n"}, NAV, ("p.yaml", "not UTF-8")),
    ("option-recover-negative", {}, ["nav", "-o", "run", "--recover-after", "-1"], ("--recover-after -1.0",)),
    ("option-time-limit-zero", {}, ["nav", "-o", "run", "--time-limit", "0"], ("--time-limit 0.0",)),
    ("option-value-echoed-whole", {}, ["nav", "-o", "run", "--goal", "1" * 100_000], ("--goal", "characters")),
    # maps and worlds
    ("map-alias-bomb", {"m.yaml": BOMB}, ["plan", "m.yaml", "--start", "0,0", "--goal", "1,1", "-o", "p.csv"],
     ("m.yaml", "aliases")),
    ("world-not-utf8", {"w.yaml": b"obstacles: \xff\n"}, ["plan", "w.yaml", "--start", "0,0", "--goal", "1,1",
                                                          "-o", "p.csv"], ("w.yaml", "not UTF-8")),
    # model files
    ("model-data-empty", {"m.json": model(data={})}, ["show", "m.json"], ("m.json", "data.rows")),
    ("model-validation-runs-text", {"m.json": model(validation_runs="abc"), "p.csv": PATH},
     ["predict", "p.csv", "--model", "m.json", "--platform", BURGER], ("m.json", "validation_runs")),
    ("model-validation-run-error-text", {"m.json": model(validation_runs=[{"run": 0, "rows": 9, "energy_error": "x"}]),
                                         "p.csv": PATH},
     ["predict", "p.csv", "--model", "m.json", "--platform", BURGER], ("m.json", "validation_runs[0]")),
    ("model-selection-text", {"m.json": model(selection="zzz")}, ["show", "m.json", "--pick", "0", "-o", "o.json"],
     ("m.json", "selection")),
    ("model-reasons-not-text", {"m.json": json.dumps({**model_doc(), "front": [
        {**model_doc()["front"][0], "safety": {"safe": False, "reasons": [{"x": 1}]}}]})},
     ["show", "m.json", "--pick", "0", "-o", "o.json"], ("m.json", "front[0].safety")),
    ("model-huge-integer", {"m.json": '{"a": ' + "9" * 100_000 + "}"}, ["show", "m.json"], ("m.json", "digits")),
    ("model-not-utf8", {"m.json": b'{"a": "\xff"}'}, ["show", "m.json"], ("m.json",)),
    ("casadi-huge-count", {"m.casadi": b"\x00" * 8 + (2 ** 62).to_bytes(8, "little") + b"\x00" * 64, "p.csv": PATH},
     ["predict", "p.csv", "--model", "m.casadi"], ("m.casadi",)),
    # the second probe's round: ranges every robot lies in, and the files' cross-checks
    ("robot-no-load-current-negative", {"rb.yaml": "name: x\nmotor:\n  no_load_current_a: -100\n", "p.csv": PATH},
     ["predict", "p.csv", "--platform", "rb.yaml"], ("rb.yaml", "motor.no_load_current_a = -100", "0 to 1000")),
    ("robot-top-speed-tiny", {"rb.yaml": "name: x\nlimits:\n  v_max_mps: 1.0e-300\n", "p.csv": PATH},
     ["predict", "p.csv", "--platform", "rb.yaml"], ("rb.yaml", "limits.v_max_mps")),
    ("robot-cutoff-above-the-pack", {"rb.yaml": "name: x\nbattery:\n  cutoff_v: 100\n", "p.csv": PATH},
     ["predict", "p.csv", "--platform", "rb.yaml"], ("rb.yaml", "battery.cutoff_v = 100", "12.6 V")),
    ("robot-ocv-negative", {"rb.yaml": "name: x\nbattery:\n  ocv_soc: [0, 1]\n  ocv_cell_v: [-4.2, -3.0]\n",
                            "p.csv": PATH}, ["predict", "p.csv", "--platform", "rb.yaml"], ("rb.yaml", "ocv_cell_v")),
    ("robot-name-huge", {"rb.yaml": "name: " + "x" * 200_000 + "\n", "p.csv": PATH},
     ["predict", "p.csv", "--platform", "rb.yaml"], ("rb.yaml", "characters")),
    ("robot-terrain-name", {"rb.yaml": "name: x\nterrain:\n  Snow: {rolling_resistance: 0.1}\n", "p.csv": PATH},
     ["predict", "p.csv", "--platform", "rb.yaml"], ("rb.yaml", "'Snow'")),
    ("recipe-unit-zero", {"log.csv": LOG, "r.yaml": recipe("{column: voltage, unit: 0*V}")}, INGEST,
     ("r.yaml", "signals.voltage: unit '0*V'")),
    ("recipe-battery-override-cells", {"log.csv": LOG, "r.yaml": recipe() + "battery: {cells_series: 2.5}\n"}, INGEST,
     ("r.yaml", "battery.cells_series = 2.5")),
    ("recipe-time-made-up", {"log.csv": LOG, "r.yaml": recipe().replace("time: {column: time, unit: s}",
                                                                        "time: {nominal: 5}")}, INGEST,
     ("r.yaml", "not a clock")),
    ("recipe-names-twice", {"log.csv": LOG, "r.yaml": recipe().replace(
        "file: {delimiter: auto, header: true}", "file: {delimiter: auto, header: false, names: [a, a]}")}, INGEST,
     ("r.yaml", "'a' twice")),
    ("log-header-only", {"log.csv": LOG.splitlines()[0] + "\n", "r.yaml": recipe()}, INGEST, ("log.csv", "no rows")),
    ("log-voltage-negative", {"log.csv": LOG.replace(",12.0\n", ",-12.0\n"), "r.yaml": recipe()}, INGEST,
     ("log.csv", "pack voltage is -12 V")),
    ("params-huge-integer", {"p.yaml": "controller:\n  horizon: " + "9" * 5000 + "\n"}, NAV, ("p.yaml", "digits")),
    ("model-input-twice", {"m.json": json.dumps({**model_doc(), "inputs": [model_doc()["inputs"][0]] * 2}),
                           "p.csv": PATH}, ["predict", "p.csv", "--model", "m.json"], ("m.json", "listed twice")),
    ("model-negative-at-rest", {"m.json": model(expression="-100 + 0*v_mps"), "p.csv": PATH},
     ["predict", "p.csv", "--model", "m.json", "--platform", BURGER, "--allow-other-model"],
     ("m.json", "-100 W", "standing still")),
    ("model-pick-negative-at-rest", {"m.json": model(front=[{**model_doc()["front"][0], "expression": "-100 + 0*v_mps"}])},
     ["show", "m.json", "--pick", "0", "-o", "o.json"], ("m.json", "-100 W standing still")),
    ("option-top-speed-tiny", {"p.csv": PATH}, ["predict", "p.csv", "--v-max", "1e-300"], ("--v-max", "0.01 to 50")),
    ("option-iterations-huge", {}, ["plan", "thesis_config1", "--start", "0,0", "--goal", "1.8,1.8", "-o", "p.csv",
                                    "--planner", "rrtstar", "--iterations", "1000000000000"], ("--iterations",)),
    ("option-plan-time-huge", {}, ["plan", "thesis_config1", "--start", "0,0", "--goal", "1.8,1.8", "-o", "p.csv",
                                   "--planner", "rrtstar", "--budget", "1e6"], ("--budget",)),
    ("option-capacity-huge", {"log.csv": LOG, "r.yaml": recipe()}, [*INGEST, "--capacity", "1e300"], ("--capacity",)),
    ("option-map-resolution-huge", {}, ["map", "build", "open_room", "-o", "m.yaml", "--resolution", "1e300"],
     ("--resolution",)),
    ("option-monitor-margin-huge", {}, ["nav", "-o", "run", "--monitor-margin", "1e300"], ("--monitor-margin",)),
    ("world-far-too-large", {"w.yaml": "name: w\nstart: [0, 0, 0]\ngoals: [[1, 1]]\nobstacles:\n  - {type: wall, "
                             "points: [[-1.0e6, 5], [1.0e6, 5]], thickness: 0.05}\n"},
     ["plan", "w.yaml", "--start", "0,0", "--goal", "1,1", "-o", "p.csv"], ("w.yaml", "cells")),
    ("terrain-polygon-far", {"w.yaml": "name: w\nstart: [0, 0, 0]\ngoals: [[1, 1]]\nobstacles: []\nterrain:\n  "
                             "default: snow\n  regions:\n    - {class: ice, polygon: [[-1.0e308, 0], [1.0e308, 0], [0, 1]]}\n"},
     ["plan", "w.yaml", "--start", "0,0", "--goal", "1,1", "-o", "p.csv"], ("w.yaml", "polygon")),
    # paths and run folders
    ("run-clock-reversed", {"run/log.parquet": _parquet(pd.DataFrame({"t_s": [0.4, 0.2, 0.0], "v_mps": [0.1] * 3,
                                                                      "omega_radps": [0.0] * 3}))}, ["predict", "run"],
     ("log.parquet", "t_s")),
    ("run-soc-above-one", {"run/log.parquet": _parquet(pd.DataFrame({"t_s": [0.0, 0.2, 0.4], "v_mps": [0.1] * 3,
                                                                     "omega_radps": [0.0] * 3, "soc": [5.0] * 3}))},
     ["predict", "run"], ("log.parquet", "soc")),
    ("run-world-a-number", {"run/log.parquet": RUN_LOG, "run/summary.json": json.dumps({"world": 123})},
     ["predict", "run"], ("summary.json", "world 123")),
    ("path-far-out", {"p.csv": "x,y\n0,0\n1e300,0\n"}, ["predict", "p.csv"], ("p.csv", "row 2")),
    ("path-nan-rows", {"p.csv": "x,y\n0,0\nnan,nan\n1,0\n"}, ["predict", "p.csv"], ("p.csv", "row 2")),
    ("path-not-utf8", {"p.csv": b"x,y\n\xff,0\n"}, ["predict", "p.csv"], ("p.csv",)),
    ("path-name-echoed-whole", {}, ["predict", "a" * 240 + ".csv"], ("characters",)),
    ("run-period-zero", {"run/log.parquet": RUN_LOG,
                         "run/summary.json": json.dumps({"control_period_s": 0})}, ["predict", "run"],
     ("summary.json", "control_period_s")),
]


@pytest.mark.parametrize(("files", "args", "words"), [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_hostile_input_is_refused_in_one_line(tmp_path: Path, powerfit_here: Cli, files: dict[str, str | bytes],
                                              args: list[str], words: tuple[str, ...]) -> None:
    for name, body in files.items():
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        if isinstance(body, bytes):
            (tmp_path / name).write_bytes(body)
        else:
            (tmp_path / name).write_text(body)
    before = {p.relative_to(tmp_path) for p in tmp_path.rglob("*")}
    rc, err = powerfit_here(*args)
    lines = err.strip().splitlines()
    assert rc == 1 and len(lines) == 1 and lines[0].startswith("powerfit: error: "), err[:2000]
    assert "Traceback" not in err and len(err) < 1000, err[:2000]
    assert all(w in err for w in words), err
    assert {p.relative_to(tmp_path) for p in tmp_path.rglob("*")} == before      # nothing written, nothing lost


def test_warnings_never_precede_the_error_line(capsys: pytest.CaptureFixture[str]) -> None:
    """numpy's "invalid value encountered" said before a refusal made it three lines: a command
    that fails says its one line; one that succeeds says each warning once, as one line, at its end."""
    import warnings

    import numpy as np
    import typer

    from powerfit.cli._app import cli_errors
    from powerfit.core.errors import ConfigError, OutputWarning

    @cli_errors
    def command(fail: bool, stranded: bool = False) -> float:
        for _ in range(3):
            value = float(np.log(np.zeros(1))[0])          # RuntimeWarning: divide by zero
        if stranded:                                        # as all_or_nothing says of an output not put back
            warnings.warn("m.json: could not be put back; the replaced output is in .m.json.kept", OutputWarning,
                          stacklevel=2)
        if fail:
            raise ConfigError("x.yaml: refused")
        return value

    with warnings.catch_warnings():
        warnings.simplefilter("default")                    # as outside a test run (which makes them errors)
        with pytest.raises(typer.Exit):
            command(True)
        assert capsys.readouterr().err == "powerfit: error: x.yaml: refused\n"
        assert command(False) == -np.inf
        assert capsys.readouterr().err == "powerfit: warning: RuntimeWarning: divide by zero encountered in log\n"
        with pytest.raises(typer.Exit):                     # what became of the user's files is said, after the error
            command(True, stranded=True)
        assert capsys.readouterr().err == ("powerfit: error: x.yaml: refused\npowerfit: warning: m.json: could not be "
                                           "put back; the replaced output is in .m.json.kept\n")


def test_a_renamed_options_old_spelling_still_runs_and_says_the_new_one(tmp_path) -> None:
    """Renamed so that one name means one thing: ingest's --time is --time-base, plan's --time and
    fit's --time-limit are --budget (the computer's time; --time-limit is the robot's). The old
    spelling runs for one release, with a warning once the command succeeds; both at once: one line."""
    import subprocess
    import sys

    def run(*args: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run([sys.executable, "-m", "powerfit", *args], cwd=tmp_path, capture_output=True, text=True,
                              timeout=120)

    old = run("plan", "thesis_config1", "--start", "0,0", "--goal", "1.8,1.8", "-o", "a.csv", "--time", "0.2")
    assert old.returncode == 0 and "--time is now --budget" in old.stderr, old.stderr
    both = run("plan", "thesis_config1", "--start", "0,0", "--goal", "1.8,1.8", "-o", "b.csv", "--time", "0.2",
               "--budget", "0.2")
    assert both.returncode == 1 and both.stderr.count("\n") == 1 and "give --budget" in both.stderr
    assert not (tmp_path / "b.csv").exists()
    new = run("plan", "thesis_config1", "--start", "0,0", "--goal", "1.8,1.8", "-o", "c.csv", "--budget", "0.2")
    assert new.returncode == 0 and "warning" not in new.stderr
