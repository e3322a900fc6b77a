"""``powerfit fit`` / ``show`` from the command line: results, Ctrl-C, and every refusal."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from powerfit.core import columns as C
from tests.clirun import here as cli
from tests.clirun import process
from tests.fit.test_fit import planted


def refused(r: subprocess.CompletedProcess[str], *needles: str) -> None:
    assert r.returncode == 1, (r.stdout[-500:], r.stderr)
    line = r.stderr.strip()
    assert len(line.splitlines()) == 1 and "Traceback" not in line, line
    for n in needles:
        assert n in line, line


@pytest.fixture(scope="module")
def workdir(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("fitcli")
    frame, _ = planted(n=1500)
    frame.to_csv(d / "t.csv", index=False)
    # an evaluation budget bounds the search, and 30 s leaves the baselines their share however
    # loaded the machine (the suite runs on both cores)
    r = cli("fit", "t.csv", "-o", "m.json", "--features", "v_mps,omega_radps", "--budget", "30",
            "--max-evaluations", "100000", "--plot", "fit.png", cwd=d)
    assert r.returncode == 0, r.stderr
    return d


def test_fit_writes_model_and_plot(workdir: Path) -> None:
    doc = json.loads((workdir / "m.json").read_text())
    assert doc["schema_version"] == 1 and doc["selected"] is not None
    assert (workdir / "fit.png").read_bytes()[:4] == b"\x89PNG"
    r = cli("show", "m.json", cwd=workdir)
    assert r.returncode == 0 and "[baseline] gradient" in r.stdout          # (cut to the terminal where it is narrow)
    assert any(line.startswith("*") for line in r.stdout.splitlines())
    read, write = os.pipe()
    os.close(read)                                             # a reader gone before the first line (`| head -0`)
    gone = subprocess.run([sys.executable, "-m", "powerfit", "show", "m.json"], cwd=workdir, stdout=write,
                          stderr=subprocess.PIPE, text=True, timeout=60)
    os.close(write)
    assert gone.returncode == 1 and gone.stderr == ""                  # says nothing of it


def test_show_pick(workdir: Path) -> None:
    doc = json.loads((workdir / "m.json").read_text())
    k = 0 if doc["selected"] != 0 else 1
    r = cli("show", "m.json", "--pick", str(k), "-o", "m2.json", cwd=workdir)
    assert r.returncode == 0, r.stderr
    assert json.loads((workdir / "m2.json").read_text())["selected"] == k
    refused(cli("show", "m.json", "--pick", "999", "-o", "m3.json", cwd=workdir), "--pick 999")
    refused(cli("show", "m.json", "--pick", "0", cwd=workdir), "-o")


def test_show_refuses_unsafe_pick(workdir: Path) -> None:
    doc = json.loads((workdir / "m.json").read_text())
    doc["front"][0]["safety"] = {"safe": False, "reasons": ["pole near v=0.1"], "notes": [], "pole": None, "max_abs": 1}
    (workdir / "u.json").write_text(json.dumps(doc))
    refused(cli("show", "u.json", "--pick", "0", "-o", "u2.json", cwd=workdir), "unsafe", "--allow-unsafe")
    assert cli("show", "u.json", "--pick", "0", "-o", "u2.json", "--allow-unsafe", cwd=workdir).returncode == 0


@pytest.mark.parametrize("payload", ["__import__('os').system('touch MARKER')", "v_mps.__class__",
                                     "(lambda: 0)()", "open('MARKER', 'w')", "mystery_var * 2"])
def test_malicious_model_is_refused_and_runs_nothing(workdir: Path, payload: str) -> None:
    doc = json.loads((workdir / "m.json").read_text())
    doc["expression"] = payload
    (workdir / "evil.json").write_text(json.dumps(doc))
    refused(cli("show", "evil.json", cwd=workdir), "evil.json", "refused to load")
    assert not (workdir / "MARKER").exists()


def test_bad_model_files(workdir: Path) -> None:
    (workdir / "bad.json").write_text("{not json")
    refused(cli("show", "bad.json", cwd=workdir), "bad.json", "not valid JSON")
    doc = json.loads((workdir / "m.json").read_text())
    doc["schema_version"] = 99
    (workdir / "v99.json").write_text(json.dumps(doc))
    refused(cli("show", "v99.json", cwd=workdir), "schema_version 99")
    for where, value, needle in ((("front", 0, "val", "r2"), 10**400, "front[0].val.r2 must be a number or null"),
                                 (("front", 0, "eval_ns_per_point"), "fast", "eval_ns_per_point must be a number"),
                                 (("schema_version",), 10**400, "schema_version 10000000000000000000… (401")):
        doc = json.loads((workdir / "m.json").read_text())
        node = doc
        for key in where[:-1]:
            node = node[key]
        node[where[-1]] = value                     # JSON's integers have no limit: no float holds this one
        (workdir / "odd.json").write_text(json.dumps(doc))
        refused(cli("show", "odd.json", cwd=workdir), needle)


def test_fit_refusals(workdir: Path, tmp_path: Path) -> None:
    frame, _ = planted(n=1500)
    frame.to_csv(tmp_path / "t.csv", index=False)
    refused(cli("fit", "t.csv", "-o", "m.json", "--target", "watts", cwd=tmp_path), "no target column 'watts'", "power_w")
    refused(cli("fit", "t.csv", "-o", "m.json", "--features", "v_mps,speed", cwd=tmp_path), "no column speed", "omega_radps")
    refused(cli("fit", "t.csv", "-o", "m.json", "--operators", "add,mull", cwd=tmp_path), "did you mean 'mul'")
    refused(cli("fit", "t.csv", "-o", "m.json", "--budget", "0", cwd=tmp_path), "--budget 0")
    import importlib.util

    if importlib.util.find_spec("pysr") is None:         # where PySR and Julia exist, the engine runs instead
        refused(cli("fit", "t.csv", "-o", "m.json", "--engine", "pysr", "--budget", "2", cwd=tmp_path), "Julia",
                "--engine operon")
    frame.head(30).to_csv(tmp_path / "small.csv", index=False)
    refused(cli("fit", "small.csv", "-o", "m.json", cwd=tmp_path), "only 30 usable rows", "at least 50")
    const = frame.assign(power_w=6.0)
    const.to_csv(tmp_path / "const.csv", index=False)
    refused(cli("fit", "const.csv", "-o", "m.json", cwd=tmp_path), "is constant")
    bad = frame.copy()
    bad.loc[: int(0.8 * len(bad)), C.POWER] = np.nan
    bad.to_csv(tmp_path / "nan.csv", index=False)
    refused(cli("fit", "nan.csv", "-o", "m.json", cwd=tmp_path), "NaN/inf", "too many")
    (tmp_path / "m.json").write_text("keep")
    refused(cli("fit", "t.csv", "-o", "m.json", cwd=tmp_path), "--force")
    assert (tmp_path / "m.json").read_text() == "keep"


def test_nan_rows_are_dropped_and_counted(tmp_path: Path) -> None:
    frame, _ = planted(n=1500)
    frame.loc[:9, C.V] = np.inf
    frame.to_csv(tmp_path / "t.csv", index=False)
    r = cli("fit", "t.csv", "-o", "m.json", "--features", "v_mps,omega_radps", "--budget", "4", "--no-baselines",
            cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert json.loads((tmp_path / "m.json").read_text())["data"]["dropped_rows"] == 10


def test_several_tables_fit_together(tmp_path: Path) -> None:
    frame, _ = planted(n=1500)
    frame.iloc[:700].to_csv(tmp_path / "a.csv", index=False)
    frame.iloc[700:].to_csv(tmp_path / "b.csv", index=False)
    r = cli("fit", "a.csv", "b.csv", "-o", "m.json", "--features", "v_mps,omega_radps", "--budget", "4",
            "--no-baselines", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    data = json.loads((tmp_path / "m.json").read_text())["data"]
    assert data["path"] == "a.csv + b.csv" and len(data["sha256"].split(",")) == 2
    assert data["rows"] == 1500 and data["val_rows"] == int((frame[C.SPLIT] == "val").sum())   # each row's own split
    refused(cli("fit", "a.csv", "c.csv", "-o", "n.json", cwd=tmp_path), "c.csv")
    refused(cli("fit", "a.csv", "./a.csv", "-o", "n.json", cwd=tmp_path), "given twice")
    assert not (tmp_path / "n.json").exists()


@pytest.mark.slow
@pytest.mark.parametrize(("signum", "after", "baselines"), [
    (signal.SIGINT, "chunk 2:", False),          # between chunks
    (signal.SIGTERM, "chunk 1:", False),         # `kill`, as a job scheduler sends it
    (signal.SIGTERM, 4.0, True),                 # seconds after the start: during the baselines or the first chunk
    (signal.SIGINT, 4.0, False),                 # inside the first chunk
])
def test_a_signal_keeps_the_front(tmp_path: Path, signum: int, after: str | float, baselines: bool) -> None:
    import time

    from powerfit.model.modelfile import load_model

    frame, _ = planted(n=1500)
    frame.to_csv(tmp_path / "t.csv", index=False)
    p = subprocess.Popen([sys.executable, "-m", "powerfit", "fit", "t.csv", "-o", "m.json", "--budget", "60",
                          "--baselines" if baselines else "--no-baselines", "--features", "v_mps,omega_radps"],
                         cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert p.stdout is not None
    if isinstance(after, str):
        for line in p.stdout:
            if line.startswith(after):
                break
    else:
        time.sleep(after)
    p.send_signal(signum)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 128 + signum, err                 # 130 for Ctrl-C, 143 for kill
    model = load_model(tmp_path / "m.json")                  # a loadable model, whatever the moment
    assert model.doc["search"]["interrupted"] and model.front and model.doc["search"]["seconds"] < 50
    assert "interrupted" in err and "Traceback" not in err and len(err.strip().splitlines()) == 1, err


def test_show_lists_members_whose_metrics_are_null(workdir: Path) -> None:
    """A member that overflowed on the validation rows has null metrics in the file; show still lists it."""
    doc = json.loads((workdir / "m.json").read_text())
    k = 0 if doc["selected"] != 0 else 1
    doc["front"][k]["val"] = {key: None for key in doc["front"][k]["val"]}
    doc["baselines"][0]["val"]["mape"] = None
    (workdir / "null.json").write_text(json.dumps(doc))
    r = cli("show", "null.json", cwd=workdir)
    assert r.returncode == 0, r.stderr
    row = next(line for line in r.stdout.splitlines() if line[2:].split()[:1] == [str(k)])
    assert row.split()[2:6] == ["—"] * 4, row


@pytest.mark.parametrize("columns", [80, 120])
def test_show_fits_the_terminal_and_rounds_constants(columns: int, tmp_path: Path) -> None:
    """`COLUMNS=80 powerfit show`: no line wider than the terminal, constants to 4 significant
    digits (the file keeps them all)."""
    import os
    import re

    from powerfit.model.modelfile import DEFAULT_MODEL

    r = process("show", str(DEFAULT_MODEL), cwd=tmp_path, env={**os.environ, "COLUMNS": str(columns)})
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert len(lines) > 5 and max(len(line) for line in lines) <= columns
    # the expressions: beside their rows where there is room, else on the indented lines below them
    shown = [re.split(r" (?:yes|NO)(?: {2,}|$)", line, maxsplit=1)[1] if re.search(r" (?:yes|NO)(?: {2,}|$)", line)
             else line.strip() for line in lines if re.search(r" (?:yes|NO)(?: {2,}|$)", line) or line.startswith("      ")]
    numbers = [m for e in shown for m in re.findall(r"\d+\.\d+", e.rstrip("…"))]
    assert numbers and max(len(m.replace(".", "").lstrip("0")) for m in numbers) <= 4
    assert json.loads(DEFAULT_MODEL.read_text())["expression"].count(".") > 0 and \
        re.search(r"\d\.\d{8,}", json.loads(DEFAULT_MODEL.read_text())["expression"])   # full precision in the file


def test_the_front_shows_whole_expressions_at_80_columns() -> None:
    """At 80 columns each member's expression is wrapped below its row, whole; wide enough, beside
    it; no line is wider than the terminal and nothing is cut."""
    from powerfit.cli._display import shown
    from powerfit.cli.fit import front_table
    from powerfit.model.modelfile import bundled_model

    doc = json.loads(bundled_model("husky_a200").read_text())
    inputs = [i["name"] for i in doc["inputs"]]
    for width in (80, 200):
        text = front_table(doc, width)
        assert max(len(line) for line in text.splitlines()) <= width and "…" not in text
        flat = "".join(text.split())                 # (a wrap may fall inside a long product)
        for m in doc["front"]:
            assert "".join(shown(m["expression"], inputs).split()) in flat
        for b in doc["baselines"]:
            assert "".join(f"[baseline] {b['name']}".split()) in flat
