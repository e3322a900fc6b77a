"""Evaluation speed of an exported power model on 1 M points, and of its Jacobian.

Targets measured in the same run on the same expression (a fitted-model-sized expression
of v, ω and SoC): the CasADi SX function (``Function.map``), the generated C compiled with
gcc and loaded by ``casadi.external``, and the NumPy module; the baseline is powerfit's own
tree evaluator (``powerfit.model.expr.evaluate``). Prints evaluations per second and ratios.

Run: ``python benchmarks/export.py``.
"""

from __future__ import annotations

import importlib.util
import json
import shutil
import tempfile
import time
from pathlib import Path

import casadi as ca
import numpy as np

from powerfit.core.ccompile import compile_c
from powerfit.export import export_model, load_power_function, power_jacobian
from powerfit.model.expr import evaluate, parse

N = 1_000_000
INPUTS = ["v_mps", "omega_radps", "soc"]
EXPR = ("6.229 + 1.4448 * abs(0.2344 * (v_mps / 0.033 + 2.4 * omega_radps) - 9.44 * v_mps) + 0.06396 * v_mps / 0.033"
        " + 0.0132 * (v_mps / 0.033)^2 + 0.35 * tanh(2.1 * omega_radps^2) * exp(-0.2 * soc)")


def best(fn, repeat: int = 3) -> float:
    t = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        t = min(t, time.perf_counter() - t0)
    return t


def main() -> None:
    rng = np.random.default_rng(0)
    env = {"v_mps": [-0.07, 0.23], "omega_radps": [-1.1, 1.1], "soc": [0.1, 1.0]}
    x = {n: rng.uniform(lo, hi, N) for n, (lo, hi) in env.items()}
    doc = {"schema_version": 1, "target": {"name": "power_w", "unit": "W", "max": 9.0},
           "inputs": [{"name": n} for n in INPUTS], "expression": EXPR, "selected": 0, "envelope": env,
           "front": [{"expression": EXPR, "complexity": 30, "val": {"r2": 1, "mse": 0, "mae": 0, "max_error": 0, "mape": 0}}]}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        (tmp / "m.json").write_text(json.dumps(doc))
        node = parse(EXPR, INPUTS)
        t_base = best(lambda: evaluate(node, x))
        rows = [("powerfit tree evaluator (baseline)", t_base, None)]
        f = load_power_function(tmp / "m.json")
        fm = f.map(N)
        args = [x[n].reshape(1, -1) for n in INPUTS]
        ref = evaluate(node, x)
        assert np.allclose(np.asarray(fm(*args)).ravel(), ref, rtol=1e-12)
        jm = power_jacobian(f).map(N)
        rows.append(("CasADi SX Function.map", best(lambda: fm(*args)), best(lambda: jm(*args))))
        if shutil.which("gcc"):
            c, _ = export_model(tmp / "m.json", "c", tmp / "power_w.c")
            compile_c(c, tmp / "libp.so")
            fc = ca.external("power_w", str(tmp / "libp.so")).map(N)
            jc = ca.external("power_w_jacobian", str(tmp / "libp.so")).map(N)
            assert np.allclose(np.asarray(fc(*args)).ravel(), ref, rtol=1e-12)
            rows.append(("generated C (gcc -O2, casadi.external)", best(lambda: fc(*args)), best(lambda: jc(*args))))
        export_model(tmp / "m.json", "numpy", tmp / "pnp.py")
        spec = importlib.util.spec_from_file_location("pnp", tmp / "pnp.py")
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        assert np.allclose(mod.power_w(**x), ref, rtol=1e-12)
        rows.append(("NumPy module", best(lambda: mod.power_w(**x)), None))
    print(f"{N:,} points, expression of {len(EXPR)} characters")
    for name, t, tj in rows:
        jac = f"   Jacobian {N / tj / 1e6:7.1f} M/s" if tj else ""
        print(f"{name:<40s} {N / t / 1e6:7.1f} M evaluations/s  ({t_base / t:5.2f}x baseline){jac}")


if __name__ == "__main__":
    main()
