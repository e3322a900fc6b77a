"""Every export target equals the model's own expression; unsafe and malicious models are refused."""

from __future__ import annotations

import importlib.util
import json
import shutil
import subprocess
import sys
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from powerfit.core.ccompile import compile_c
from powerfit.core.errors import ExportError
from powerfit.export import export_model, load_power_function, power_jacobian, to_casadi
from powerfit.model.expr import evaluate, parse
from powerfit.model.modelfile import model_from_dict
from tests.clirun import here as cli

INPUTS = ["v_mps", "omega_radps", "soc"]
EXPR = "6.01 + 2.5 * v_mps + 21.3 * v_mps^2 + 1.2 * abs(omega_radps) * exp(-0.3 * soc) + 0.1 * tanh(3 * omega_radps) / (1.5 + soc)"
ENV = {"v_mps": [-0.07, 0.23], "omega_radps": [-1.1, 1.1], "soc": [0.1, 1.0]}
THESIS_EQ_3_8 = "0.693 + 0.404*v_mps*omega_radps + 0.196*omega_radps^2*(soc^6) + (0.008 + 0.010*sin((v_mps - 0.739)^-3)/(v_mps - 0.222*omega_radps))"


def model_doc(expr: str = EXPR, env: dict | None = None) -> dict:
    env = env or ENV
    member = {"expression": expr, "expression_normalized": expr, "complexity": 20, "length": 20,
              "train": {"r2": 0.99, "mse": 0.01, "mae": 0.05, "max_error": 0.3, "mape": 0.8},
              "val": {"r2": 0.98, "mse": 0.012, "mae": 0.06, "max_error": 0.35, "mape": 0.9},
              "eval_ns_per_point": 5.0, "safety": {"safe": True, "reasons": [], "notes": [], "pole": None, "max_abs": 8}}
    return {"schema_version": 1, "target": {"name": "power_w", "unit": "W", "min": 5.5, "max": 9.0},
            "inputs": [{"name": n, "unit": "", "min": env[n][0], "max": env[n][1]} for n in INPUTS],
            "normalization": {"method": "none", "columns": {}}, "expression": expr, "expression_normalized": expr,
            "selected": 0, "front": [member], "envelope": env, "engine": {"name": "test", "version": "0"},
            "data": {"rows": 1000}}


@pytest.fixture(scope="module")
def model_file(tmp_path_factory) -> Path:
    p = tmp_path_factory.mktemp("export") / "model.json"
    p.write_text(json.dumps(model_doc()))
    return p


@pytest.fixture(scope="module")
def rows() -> dict[str, np.ndarray]:
    rng = np.random.default_rng(0)
    return {n: rng.uniform(lo, hi, 2000) for n, (lo, hi) in ENV.items()}


def reference(rows: dict[str, np.ndarray]) -> np.ndarray:
    return evaluate(parse(EXPR, INPUTS), rows)


def call(f: ca.Function, rows: dict[str, np.ndarray]) -> np.ndarray:
    n = len(rows[INPUTS[0]])
    return np.asarray(f.map(n)(*[rows[k].reshape(1, -1) for k in INPUTS])).ravel()


def test_casadi_function(model_file: Path, rows) -> None:
    f = load_power_function(model_file)
    assert f.name() == "power_w" and [f.name_in(i) for i in range(f.n_in())] == INPUTS and f.name_out(0) == "power_w"
    assert call(f, rows) == pytest.approx(reference(rows), rel=1e-9)


def test_casadi_module_is_standalone(model_file: Path, tmp_path: Path, rows) -> None:
    out = tmp_path / "power_model.py"
    export_model(model_file, "casadi", out)
    text = out.read_text()
    assert "sha256" in text and "envelope" in text and "import casadi as ca" in text and "powerfit" not in text.split('"""')[2]
    r = subprocess.run([sys.executable, "-c", f"import sys; sys.path.insert(0, {str(tmp_path)!r}); import power_model as m; "
                        "f = m.power_function(); print(float(f(0.1, 0.5, 0.8)))"], capture_output=True, text=True)
    expected = float(evaluate(parse(EXPR, INPUTS), {"v_mps": 0.1, "omega_radps": 0.5, "soc": 0.8}))
    assert float(r.stdout) == pytest.approx(expected, rel=1e-12), r.stderr
    with pytest.raises(ExportError, match="is code and is never loaded"):    # a module is code: nav refuses it
        load_power_function(out)
    spec = importlib.util.spec_from_file_location("pm", out)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)                # the user's own choice, as a script would
    f = mod.power_function()
    assert call(f, rows) == pytest.approx(reference(rows), rel=1e-9)
    jac = mod.power_jacobian()
    x = [0.1, 0.5, 0.8]
    h = 1e-6
    for i in range(3):
        up, dn = list(x), list(x)
        up[i] += h
        dn[i] -= h
        fd = (float(f(*up)) - float(f(*dn))) / (2 * h)
        assert float(jac(*x)[i]) == pytest.approx(fd, rel=1e-5, abs=1e-7)


@pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc is not installed")
def test_c_code_compiles_and_matches(model_file: Path, tmp_path: Path, rows) -> None:
    written = export_model(model_file, "c", tmp_path / "power_w.c")
    assert [p.suffix for p in written] == [".c", ".h"]
    lib = tmp_path / "libpower.so"
    compile_c(written[0], lib)
    f = ca.external("power_w", str(lib))
    assert call(f, rows) == pytest.approx(reference(rows), rel=1e-9)
    jac = ca.external("power_w_jacobian", str(lib))
    assert jac.n_out() == 3


def test_numpy_module(model_file: Path, tmp_path: Path, rows) -> None:
    out = tmp_path / "power_np.py"
    export_model(model_file, "numpy", out)
    spec = importlib.util.spec_from_file_location("pnp", out)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    assert mod.power_w(**rows) == pytest.approx(reference(rows), rel=1e-12)


def test_sympy_and_latex(model_file: Path, tmp_path: Path, rows) -> None:
    import sympy as sp

    export_model(model_file, "sympy", tmp_path / "p.srepr")
    expr = sp.sympify((tmp_path / "p.srepr").read_text())      # our own srepr output, in a test
    f = sp.lambdify([sp.Symbol(n, real=True) for n in INPUTS], expr, "numpy")
    assert f(*(rows[n] for n in INPUTS)) == pytest.approx(reference(rows), rel=1e-9)
    export_model(model_file, "latex", tmp_path / "p.tex")
    tex = (tmp_path / "p.tex").read_text()
    assert "\nP = " in tex and r"\tanh" in tex and r"\omega" in tex and r"\mathrm{SoC}" in tex


GOLDEN_MATLAB = ("P = (((((6.01) + ((2.5) .* v_mps)) + ((21.3) .* (v_mps .^ (2.0)))) + "
                 "(((1.2) .* abs(omega_radps)) .* exp(((-0.3) .* soc)))) + "
                 "(((0.1) .* tanh(((3.0) .* omega_radps))) ./ ((1.5) + soc)));")


def test_matlab_function_file(model_file: Path, tmp_path: Path) -> None:
    out = tmp_path / "power_w.m"
    export_model(model_file, "matlab", out)
    lines = out.read_text().splitlines()
    assert lines[0] == "function P = power_w(v_mps, omega_radps, soc)"
    body = next(line for line in lines if line.startswith("P = "))
    assert body.replace(" ", "") == GOLDEN_MATLAB.replace(" ", "")
    assert lines[-1] == "end"
    if shutil.which("octave"):
        r = subprocess.run(["octave", "--no-gui", "--quiet", "--eval", f"addpath('{tmp_path}'); disp(power_w(0.1, 0.5, 0.8))"],
                           capture_output=True, text=True, timeout=120)
        expected = float(evaluate(parse(EXPR, INPUTS), {"v_mps": 0.1, "omega_radps": 0.5, "soc": 0.8}))
        assert float(r.stdout) == pytest.approx(expected, rel=1e-6)


def test_clamp_saturates_to_the_envelope(tmp_path: Path) -> None:
    p = tmp_path / "m.json"
    p.write_text(json.dumps(model_doc()))
    f = to_casadi(model_from_dict(json.loads(p.read_text())), clamp=True)
    inside = float(f(ENV["v_mps"][1], 0.2, 0.5))
    assert float(f(5.0, 0.2, 0.5)) == pytest.approx(inside, rel=1e-12)
    export_model(p, "numpy", tmp_path / "c.py", clamp=True)
    spec = importlib.util.spec_from_file_location("cl", tmp_path / "c.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    assert float(mod.power_w(5.0, 0.2, 0.5)) == pytest.approx(inside, rel=1e-12)


def test_thesis_expression_is_refused_with_the_pole(tmp_path: Path) -> None:
    env = {"v_mps": [0.0, 1.0], "omega_radps": [0.0, 1.0], "soc": [0.0, 1.0]}
    (tmp_path / "thesis.json").write_text(json.dumps(model_doc(THESIS_EQ_3_8, env)))   # the file claims 'safe'
    r = cli("export", "thesis.json", "--to", "casadi", "-o", "t.py", cwd=tmp_path)
    assert r.returncode == 1 and "Traceback" not in r.stderr
    assert "v_mps - 0.222 * omega_radps" in r.stderr and "pole near" in r.stderr and "--allow-unsafe" in r.stderr
    assert not (tmp_path / "t.py").exists()
    assert cli("export", "thesis.json", "--to", "casadi", "-o", "t.py", "--allow-unsafe", cwd=tmp_path).returncode == 0


@pytest.mark.parametrize("payload", ["__import__('os').system('touch MARKER')", "soc.__class__.__bases__",
                                     "(lambda: open('MARKER','w'))()", "unknown_name + 1"])
def test_malicious_model_runs_nothing(tmp_path: Path, payload: str) -> None:
    doc = model_doc()
    doc["expression"] = payload
    (tmp_path / "evil.json").write_text(json.dumps(doc))
    for target in ("casadi", "c", "numpy"):
        r = cli("export", "evil.json", "--to", target, "-o", f"out_{target}", cwd=tmp_path)
        assert r.returncode == 1 and "refused to load" in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "MARKER").exists()
    assert not list(tmp_path.glob("out_*"))


def test_output_exists_is_untouched(model_file: Path, tmp_path: Path) -> None:
    out = tmp_path / "p.py"
    out.write_text("mine")
    r = cli("export", str(model_file), "--to", "casadi", "-o", str(out), cwd=tmp_path)
    assert r.returncode == 1 and "--force" in r.stderr and out.read_text() == "mine"


def test_jacobian_function(model_file: Path) -> None:
    f = load_power_function(model_file)
    j = power_jacobian(f)
    assert [j.name_out(i) for i in range(3)] == [f"dpower_w_d{n}" for n in INPUTS]
    assert float(j(0.1, 0.5, 0.8)[0]) == pytest.approx(2.5 + 2 * 21.3 * 0.1, rel=1e-12)


def test_smoothed_abs_for_controllers(model_file: Path, rows) -> None:
    exact = load_power_function(model_file)
    smooth = load_power_function(model_file, smooth_abs=0.01)
    diff = np.abs(call(smooth, rows) - call(exact, rows))
    assert diff.max() <= 1.2 * 0.01 + 1e-12 and diff.max() > 0       # the one |.| term has coefficient <= 1.2
    g = power_jacobian(smooth)
    assert np.isfinite(float(g(0.1, 0.0, 0.8)[1]))                     # differentiable at omega = 0


def test_exported_code_takes_the_inputs_it_uses(tmp_path: Path) -> None:
    """An expression in v and ω from a model with three inputs: every target takes v, ω (in the
    model's order); --all-inputs keeps the full signature for a controller that wants it."""
    import ast
    import subprocess
    import sys

    p = tmp_path / "vw.json"
    p.write_text(json.dumps(model_doc("6 + 2.5 * v_mps + 1.2 * abs(omega_radps)")))
    f = load_power_function(p)
    assert [f.name_in(i) for i in range(f.n_in())] == ["v_mps", "omega_radps"]
    assert float(f(0.2, -0.5)) == pytest.approx(6 + 0.5 + 0.6)
    export_model(p, "numpy", tmp_path / "vw_np.py")
    tree = ast.parse((tmp_path / "vw_np.py").read_text())
    fn = next(n for n in tree.body if isinstance(n, ast.FunctionDef))
    assert [a.arg for a in fn.args.args] == ["v_mps", "omega_radps"]
    export_model(p, "function", tmp_path / "all.casadi", all_inputs=True)
    g = load_power_function(tmp_path / "all.casadi")
    assert [g.name_in(i) for i in range(g.n_in())] == INPUTS
    r = subprocess.run([sys.executable, "-m", "powerfit", "export", str(p), "--to", "casadi", "-o", "m.py"],
                       cwd=tmp_path, capture_output=True, text=True)
    assert r.returncode == 0 and "inputs v_mps, omega_radps" in r.stdout, r.stderr


def test_every_target_has_one_writer() -> None:
    from powerfit.export import Target
    from powerfit.export.writers import WRITERS

    assert set(WRITERS) == set(Target)
