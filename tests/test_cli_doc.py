"""cli.md is generated from the app and must match it; every command answers --help."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from powerfit.cli._app import PIPELINE_ORDER
from powerfit.cli.clidoc import render

ROOT = Path(__file__).resolve().parents[1]


def test_cli_md_is_current() -> None:
    assert (ROOT / "cli.md").read_text() == render(), "cli.md is stale: run `make cli-doc`"


#: run with COLUMNS set: every command's --help, as JSON {command: [exit code, text, [option names]]}
_RENDER_ALL = """
import contextlib, io, json, sys
from powerfit.cli import main
from powerfit.cli._app import register
from typer.main import get_command

def walk(cmd, path):
    yield path, cmd
    for name, sub in sorted((getattr(cmd, "commands", None) or {}).items()):
        yield from walk(sub, [*path, name])

out = {}
for path, cmd in walk(get_command(register()), []):
    names = [n for p in cmd.params if not getattr(p, "hidden", False)
             for n in (*p.opts, *getattr(p, "secondary_opts", ())) if n.startswith("-")]
    text, code = io.StringIO(), 0
    sys.argv = ["powerfit", *path, "--help"]
    with contextlib.redirect_stdout(text):
        try:
            main()
        except SystemExit as exc:
            code = exc.code or 0
    out[" ".join(path)] = [code, text.getvalue(), names]
print(json.dumps(out))
"""


@pytest.mark.parametrize("columns", [80, 120])
def test_every_help_fits_its_terminal_and_never_cuts_a_name(columns: int) -> None:
    """At 80 columns the help is click's plain form (rich's boxed table cut option names and defaults
    to "--max-complexi…", "turtlebot3_burg…"), at 120 rich's panels: in both every option's every
    name is there whole, nothing is cut, and no line is wider than the terminal."""
    import json

    r = subprocess.run([sys.executable, "-c", _RENDER_ALL], capture_output=True, text=True, timeout=120,
                       env={**os.environ, "COLUMNS": str(columns)})
    helps = json.loads(r.stdout)
    assert len(helps) >= 20 and "nav" in helps and "experiment thesis" in helps, r.stderr
    for command, (code, text, names) in helps.items():
        assert code == 0 and "Usage" in text, (command, text)
        assert "…" not in text, (command, [line for line in text.splitlines() if "…" in line])
        assert max(len(line.rstrip()) for line in text.splitlines()) <= columns, command
        words = set(text.replace(",", " ").replace("/", " ").split())
        assert [n for n in names if n not in words] == [], (command, text)
    assert len(helps["nav"][1].splitlines()) < 160          # (it was 360 lines at 80 columns)
    assert all(f"{panel}:" in helps["nav"][1] or panel in helps["nav"][1] for panel in ("Map and goal", "ROS"))


def test_help_reads_in_pipeline_order_without_type_noise() -> None:
    """Commands in the order a user runs them; flags carry no `<bool>`, text options a named shape."""
    env = {**os.environ, "COLUMNS": "120"}
    top = subprocess.run([sys.executable, "-m", "powerfit", "--help"], capture_output=True, text=True, env=env,
                         timeout=60).stdout
    listed = [line.split()[1] for line in top.splitlines() if line.startswith("│ ") and line.split()[1].isalpha()
              and line.split()[1] in PIPELINE_ORDER]
    assert listed == list(PIPELINE_ORDER)
    for cmd in (["nav"], ["ingest"], ["experiment", "thesis"]):
        out = subprocess.run([sys.executable, "-m", "powerfit", *cmd, "--help"], capture_output=True, text=True,
                             env=env, timeout=60).stdout
        assert "<bool>" not in out, (cmd, out)
        options = [line for line in out.splitlines() if " --" in line]
        assert options and not any("<str>" in line for line in options), (cmd, out)
    nav = subprocess.run([sys.executable, "-m", "powerfit", "nav", "--help"], capture_output=True, text=True,
                         env=env, timeout=60).stdout
    assert "X,Y[,TH]" in nav and "<thesis|fast>" in nav


def test_usage_error_exits_2() -> None:
    """A usage error reads like every other error: one line, what is wrong, where the help is."""
    for args, needle in ((["ingest"], "Missing argument"), (["nav", "--profile", "turbo", "-o", "x"], "'turbo'"),
                         (["nav", "--seed", "-1", "-o", "x"], "--seed"), (["frobnicate"], "No such command")):
        r = subprocess.run([sys.executable, "-m", "powerfit", *args], capture_output=True, text=True, timeout=60)
        assert r.returncode == 2 and r.stderr.count("\n") == 1 and r.stderr.startswith("powerfit: error: "), r.stderr
        assert needle in r.stderr and "--help`)" in r.stderr


def test_the_cli_loads_without_the_slow_libraries_it_needs_only_at_work() -> None:
    """Every command's module is loaded for ``--help`` and for a refused option: the libraries the
    work needs (pandas, scipy, matplotlib, CasADi ...: 1.5 s of imports) wait for the work."""
    slow = ("pandas", "scipy", "matplotlib", "casadi", "pyarrow", "sklearn", "dask", "rosbags", "mcap", "PIL")
    code = f"import sys, powerfit.cli as c; c.register(); print(sorted(m for m in {slow!r} if m in sys.modules))"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert r.stdout.strip() == "[]"
