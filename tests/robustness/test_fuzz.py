"""Property-based fuzzing of every reader a user's file reaches: each input either loads or is
refused with one powerfit error of one line — never another exception, never a traceback.
1,000 generated cases per reader."""

from __future__ import annotations

import copy
import json
import tempfile
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from powerfit.cli import _options as opt
from powerfit.core.errors import PowerfitError
from powerfit.core.maps import load_map
from powerfit.core.robot import load_platform
from powerfit.ingest import open_log
from powerfit.ingest.inspect import inspect_log
from powerfit.model.expr import parse, to_string
from powerfit.model.modelfile import model_from_dict
from tests.export.test_export import model_doc

MANY = settings(max_examples=1000, deadline=None, suppress_health_check=[HealthCheck.too_slow])
#: the fuzzers that write and read files, 20 ms an example: 300 of them keep make test in its 8 minutes
FILES = settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
NAMES = ["v_mps", "omega_radps", "soc"]


def _one_line(err: PowerfitError) -> None:
    text = str(err)
    assert text and "\n" not in text and len(text) < 2000, text


def loads_or_refuses(fn: Any, *args: Any) -> Any:
    try:
        return fn(*args)
    except PowerfitError as err:
        _one_line(err)
        return None


TOKENS = st.sampled_from(["v_mps", "omega_radps", "soc", "x", "1", "0.5", "1e308", "1e-9", "+", "-", "*", "/",
                          "^", "**", "(", ")", ",", "exp", "log", "sqrt", "tan", "abs", "pow", "__import__",
                          "lambda", "'", ";", " ", "e", "."])


@MANY
@given(st.lists(TOKENS, max_size=40).map("".join) | st.text(max_size=60))
def test_expression_parser(text: str) -> None:
    node = loads_or_refuses(parse, text, NAMES)
    if node is not None:
        assert parse(to_string(node), NAMES) == node          # what loads round-trips exactly


@MANY
@given(st.integers(1, 30_000), st.sampled_from(["-", "+", "^", "(", "-(", "sqrt("]))
def test_expression_bombs(n: int, op: str) -> None:
    text = {"-": "-" * n + "v_mps", "+": "+".join(["v_mps"] * n), "^": "v_mps" + "^2" * n,
            "(": "(" * n + "v_mps" + ")" * n, "-(": "-(" * n + "1" + ")" * n,
            "sqrt(": "sqrt(" * n + "soc" + ")" * n}[op]
    loads_or_refuses(parse, text, NAMES)


# (an integer no float holds: YAML's and JSON's integers have no limit)
JSON = st.recursive(st.none() | st.booleans() | st.integers() | st.just(10**400) | st.floats(allow_nan=True)
                    | st.text(max_size=20),
                    lambda kids: st.lists(kids, max_size=4) | st.dictionaries(st.text(max_size=8), kids, max_size=4),
                    max_leaves=12)
PATHS = [("target",), ("target", "name"), ("target", "unit"), ("target", "max"), ("inputs",), ("inputs", 0),
         ("inputs", 0, "name"), ("expression",), ("selected",), ("front",), ("front", 0), ("front", 0, "expression"),
         ("front", 0, "complexity"), ("front", 0, "val"), ("front", 0, "val", "r2"),
         ("front", 0, "eval_ns_per_point"), ("front", 0, "safety"),
         ("envelope",), ("envelope", "v_mps"), ("envelope", "v_mps", 0), ("engine",), ("engine", "name"),
         ("data",), ("data", "rows"), ("normalization",), ("schema_version",), ("coverage",),
         ("coverage", "regimes"), ("coverage", "regimes", 0), ("coverage", "regimes", 0, "regime"),
         ("coverage", "regimes", 0, "train_rows"), ("coverage", "regimes", 0, "val_share")]
COVERAGE = {"regimes": [{"regime": "standing", "train_rows": 10, "train_share": 0.1, "val_rows": 2, "val_share": 0.2}],
            "warnings": []}


@MANY
@given(st.sampled_from(PATHS), JSON | st.sampled_from(["lambda", "x\"\"\"", "*/", "1e999", "-1", "nan", 10**400]))
def test_model_file_fields(path: tuple[Any, ...], value: Any) -> None:
    doc = copy.deepcopy({**model_doc(), "coverage": COVERAGE})
    node: Any = doc
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    model = loads_or_refuses(model_from_dict, json.loads(json.dumps(doc)), "fuzz.json")
    if model is not None:                   # what loads, show can print
        from powerfit.cli.fit import _coverage, front_table

        assert front_table(dict(model.doc)) and _coverage(dict(model.doc)) is not None


@FILES
@given(st.dictionaries(st.sampled_from(["image", "resolution", "origin", "negate", "occupied_thresh",
                                        "free_thresh", "mode"]), JSON, max_size=7),
       st.binary(max_size=64) | st.builds(lambda w, h, m, body: f"P5 {w} {h} {m}\n".encode() + body,
                                            st.integers(-2, 9), st.integers(-2, 9), st.integers(-1, 70000),
                                            st.binary(max_size=100)))
def test_map_yaml_and_pgm(meta: dict[str, Any], pgm: bytes) -> None:
    import yaml

    with tempfile.TemporaryDirectory() as d:
        (Path(d) / "m.pgm").write_bytes(pgm)
        meta = {"image": "m.pgm", "resolution": 0.05, "origin": [0, 0, 0], **meta}
        try:
            text = yaml.safe_dump(meta)
        except yaml.YAMLError:
            return
        (Path(d) / "m.yaml").write_text(text)
        loads_or_refuses(load_map, Path(d) / "m.yaml")


CSV_HEADERS = st.sampled_from(["%time,field.voltage,field.current", "time,voltage,current",
                               "%time,field.twist.twist.linear.x,field.twist.twist.angular.z,"
                               "field.pose.pose.position.x,field.pose.pose.position.y",
                               "a,b", "", "%time", "time;voltage", "\ufeff%time,field.data"])
CELLS = st.sampled_from(["1", "0", "-1", "1e18", "1.5e9", "nan", "inf", "", "x", "1,2", '"', "1700000000.5"])


@FILES
@given(CSV_HEADERS, st.lists(st.lists(CELLS, max_size=6).map(",".join), max_size=8))
def test_csv_readers(header: str, rows: list[str]) -> None:
    with tempfile.TemporaryDirectory() as d:
        f = Path(d) / "battery_state.csv"
        f.write_text("\n".join([header, *rows]) + "\n")

        def read() -> None:
            with open_log(f) as lf:
                lf.read(list(lf.topics))

        loads_or_refuses(read)
        loads_or_refuses(lambda: inspect_log(f)[0].close())


@MANY
@given(st.text(max_size=30), st.floats(allow_nan=True, allow_infinity=True))
def test_option_parsing(text: str, number: float) -> None:
    loads_or_refuses(opt.point, text, "--goal")
    loads_or_refuses(opt.pose, text, "--start")
    loads_or_refuses(opt.int_list, text, "--configs", range(1, 6))
    loads_or_refuses(opt.positive, number, "--time-limit")
    loads_or_refuses(opt.finite, number, "--monitor-margin")
    loads_or_refuses(load_platform, text or "x")


@pytest.mark.parametrize("args", [
    ["nav", "-o", "r", "--start", "nan,0,0"], ["nav", "-o", "r", "--goal", "1,2,3"], ["nav", "-o", "r", "--wait", "-1"],
    ["plan", "thesis_config1", "--start", "0,0", "--goal", "1,1", "-o", "p.csv", "--spacing", "0"],
    ["plan", "thesis_config1", "--start", "0,0", "--goal", "1,1", "-o", "p.csv", "--inflate", "-1"],
    ["simulate", "teleop", "-o", "s.bag", "--minutes", "inf"], ["simulate", "teleop", "-o", "s.bag", "--minutes", "1e6"],
    ["simulate", "teleop", "-o", "s.bag", "--minutes", "0.1", "--full-discharge"],
    ["map", "build", "thesis_config1", "-o", "m.yaml", "--resolution", "1e-5"],
    ["experiment", "thesis", "-o", "e", "--configs", "1,9"], ["experiment", "thesis", "-o", "e", "--time-limit", "nan"],
    ["export", "nosuch.json", "--to", "casadi", "-o", "x.py"], ["show", "nosuch.json"],
])
def test_bad_values_are_refused_in_one_line(tmp_path: Path, args: list[str]) -> None:
    from tests.clirun import here

    r = here(*args, cwd=tmp_path)
    out = r.stderr.strip()
    assert r.returncode == 1, (args, r.stdout, r.stderr)
    assert "Traceback" not in r.stdout + r.stderr and len(out.splitlines()) == 1, out
    assert not list(tmp_path.iterdir())
