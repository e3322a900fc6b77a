"""The stages import one way (architecture.md): a walk over every import in the package, lazy
ones inside functions included."""

from __future__ import annotations

import ast
from pathlib import Path

import powerfit

ROOT = Path(powerfit.__file__).parent
#: What each part of the package may import of powerfit (besides itself).
ALLOWED: dict[str, set[str]] = {
    "core": {"_version"},
    "_version": set(),
    "model": {"core"},
    "fit": {"core", "model"},
    "export": {"core", "model"},
    "ingest": {"core"},
    "nav": {"core", "model"},
    "sim": {"core"},
    # the robot over ROS; a ROS 2 drive's telemetry is a navigator behaviour
    "ros": {"core", "sim", "nav"},
    # composition layers: anything but the CLI
    "experiment": {"core", "model", "fit", "export", "ingest", "nav", "sim", "ros", "mission", "runfolder", "routes",
                   "learn"},
    "routes": {"core", "model", "export", "nav", "sim"},
    # the terrain a robot learns from its power: a model's fit record, routes on the learnt map
    "learn": {"core", "model", "fit", "nav", "sim", "routes"},
    "mission": {"core", "model", "export", "nav", "sim", "ros", "routes", "learn"},
    # a drive's run folder, written and read back, and a run priced again
    "runfolder": {"core", "model", "export", "nav", "sim", "routes", "mission", "learn"},
    "estimator": {"core", "model", "fit", "export"},
    # goals served one after another over ROS 2: missions on one connected robot
    "serve": {"core", "mission", "runfolder", "ros", "sim"},
    "__init__": {"_version", "core", "model", "fit", "export", "ingest", "nav", "sim", "ros", "mission", "runfolder", "routes",
                 "experiment", "estimator"},
    # the executable: its signal handlers first, then the command line
    "__main__": {"_entry"},
    "_entry": {"cli"},
    "cli": {"core", "model", "fit", "export", "ingest", "nav", "sim", "ros", "mission", "runfolder", "routes",
            "experiment", "estimator", "learn", "serve"},
}


def _part(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def _imports(path: Path) -> list[tuple[int, str]]:
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.append((node.lineno, node.module))
            if node.module == "powerfit":             # from powerfit import x: x is the part
                out += [(node.lineno, f"powerfit.{a.name}") for a in node.names]
    return [(n, m) for n, m in out if m == "powerfit" or m.startswith("powerfit.")]


def test_every_import_runs_the_allowed_way() -> None:
    bad = []
    for path in sorted(ROOT.rglob("*.py")):
        rel = path.relative_to(ROOT)
        here = rel.stem if len(rel.parts) == 1 else rel.parts[0]
        assert here in ALLOWED, f"{rel}: a new part of the package; add it to ALLOWED with its imports"
        for line, module in _imports(path):
            if module == "powerfit":
                continue
            there = _part(module)
            if there != here and there not in ALLOWED[here]:
                bad.append(f"{rel}:{line} imports {module} ({here} -> {there})")
    assert not bad, "\n".join(bad)


def test_the_check_sees_a_forbidden_import(tmp_path: Path) -> None:
    f = tmp_path / "x.py"
    f.write_text("def f():\n    from powerfit.sim import Simulator\n")
    assert _imports(f) == [(2, "powerfit.sim")] and "sim" not in ALLOWED["nav"]
