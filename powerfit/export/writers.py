"""One writer per export target, as PySR keeps one ``export_*`` module per target.

Each writer takes an :class:`ExportJob` — the checked expression, the inputs the code takes,
their envelope, the header that names the model file and its digest, the output path and the
options — and writes its files atomically, returning them. :data:`WRITERS` maps each
:class:`~powerfit.export.api.Target` to its writer; :func:`outputs_of` names the files a
target writes, so that they are checked before any work.
"""

from __future__ import annotations

import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from powerfit.core.errors import ExportError
from powerfit.core.outputs import atomic_path, check_output
from powerfit.export.api import Target, power_jacobian, to_casadi
from powerfit.export.targets import matlab_code, python_code
from powerfit.model.expr import Node, to_sympy
from powerfit.model.modelfile import PowerModel

__all__ = ["WRITERS", "ExportJob", "outputs_of"]


@dataclass(frozen=True)
class ExportJob:
    model: PowerModel
    node: Node                               # the selected expression, safety-checked
    names: list[str]                         # the inputs the code takes, in the model's order
    envelope: dict[str, tuple[float, float]]
    head: list[str]                          # the header: model file, digest, selection, scores
    output: Path
    clamp: bool = False
    allow_unsafe: bool = False
    all_inputs: bool = False


def outputs_of(target: Target, output: Path) -> list[Path]:
    return [output.with_suffix(".c"), output.with_suffix(".h")] if target is Target.c else [output]


def _write(path: Path, text: str, force: bool) -> list[Path]:
    check_output(path, force=force)
    with atomic_path(path, force=force) as tmp:
        tmp.write_text(text)
    return [path]


def _function(job: ExportJob, force: bool) -> list[Path]:
    """casadi.Function.save: an expression graph nav can load as data."""
    check_output(job.output, force=force)
    f = to_casadi(job.model, clamp=job.clamp, allow_unsafe=job.allow_unsafe, all_inputs=job.all_inputs)
    with atomic_path(job.output, force=force) as tmp:
        f.save(str(tmp))
    return [job.output]


def _c(job: ExportJob, force: bool) -> list[Path]:
    """C by CasADi's code generator: the function and its gradient, with a header file."""
    import casadi as ca

    outs = outputs_of(Target.c, job.output)
    for p in outs:
        check_output(p, force=force)
    f = to_casadi(job.model, clamp=job.clamp, allow_unsafe=job.allow_unsafe, all_inputs=job.all_inputs)
    with tempfile.TemporaryDirectory(prefix="powerfit-codegen-") as work:
        gen = ca.CodeGenerator("pf_codegen.c", {"with_header": True})
        gen.add(f)
        gen.add(power_jacobian(f))
        gen.generate(f"{work}/")                # CasADi writes pf_codegen.c and .h into work/
        body = (Path(work) / "pf_codegen.c").read_text().replace('#include "pf_codegen.h"', f'#include "{outs[1].name}"')
        _write(outs[0], "/* " + "\n * ".join(job.head) + "\n */\n" + body, force)
        _write(outs[1], (Path(work) / "pf_codegen.h").read_text(), force)
    return outs


def _casadi(job: ExportJob, force: bool) -> list[Path]:
    """A Python module that needs only casadi: power_function() and power_jacobian()."""
    target, names = job.model.target, job.names
    clamp_lines = [f"    {n} = ca.fmin(ca.fmax({n}, {lo!r}), {hi!r})" for n, (lo, hi) in job.envelope.items()] \
        if job.clamp else []
    text = "\n".join([
        '"""Power model exported by powerfit for CasADi (physical units in, watts out).', "",
        *job.head, "", "Needs only casadi. `power_function()` returns a casadi.Function named "
        f"'{target}' with inputs {', '.join(names)}; `power_jacobian()` its gradient.", '"""', "",
        "import casadi as ca", "",
        f"INPUTS = {tuple(names)!r}", f"ENVELOPE = {job.envelope!r}", f"CLAMPED = {job.clamp!r}", "", "",
        f"def _expr({', '.join(names)}):", *clamp_lines, f"    return {python_code(job.node, 'ca')}", "", "",
        "def power_function() -> ca.Function:",
        "    syms = [ca.SX.sym(n) for n in INPUTS]",
        f"    return ca.Function({target!r}, syms, [_expr(*syms)], list(INPUTS), [{target!r}])", "", "",
        "def power_jacobian() -> ca.Function:",
        "    syms = [ca.SX.sym(n) for n in INPUTS]",
        "    out = _expr(*syms)",
        f"    return ca.Function({target + '_jacobian'!r}, syms, [ca.gradient(out, s) for s in syms], list(INPUTS),",
        f"                       ['d{target}_d' + n for n in INPUTS])", ""])
    return _write(job.output, text, force)


def _numpy(job: ExportJob, force: bool) -> list[Path]:
    """A vectorised NumPy function."""
    target, names = job.model.target, job.names
    clamp_lines = [f"    {n} = np.clip({n}, {lo!r}, {hi!r})" for n, (lo, hi) in job.envelope.items()] if job.clamp else []
    text = "\n".join(['"""Power model exported by powerfit as a vectorised NumPy function.', "", *job.head, '"""', "",
                      "import numpy as np", "", f"INPUTS = {tuple(names)!r}", "", "",
                      f"def {target}({', '.join(names)}):",
                      f'    """{target} [W] from arrays (broadcast) of {", ".join(names)}."""',
                      *[f"    {n} = np.asarray({n}, dtype=float)" for n in names], *clamp_lines,
                      "    with np.errstate(all='ignore'):", f"        return {python_code(job.node, 'np')}", ""])
    return _write(job.output, text, force)


def _matlab(job: ExportJob, force: bool) -> list[Path]:
    """A MATLAB function file named after the output."""
    fname = job.output.stem
    if not fname.isidentifier():
        raise ExportError(f"{job.output}: a MATLAB function file needs a name that is a valid identifier")
    clamp_lines = [f"{n} = min(max({n}, {lo!r}), {hi!r});" for n, (lo, hi) in job.envelope.items()] if job.clamp else []
    text = "\n".join([f"function P = {fname}({', '.join(job.names)})", *[f"% {h}" for h in job.head],
                      "% Element-wise: inputs may be arrays of one size.", *clamp_lines,
                      f"P = {matlab_code(job.node)};", "end", ""])
    return _write(job.output, text, force)


def _sympy(job: ExportJob, force: bool) -> list[Path]:
    """SymPy's srepr: the exact expression tree."""
    import sympy as sp

    return _write(job.output, sp.srepr(to_sympy(job.node)) + "\n", force)


#: how the canonical inputs are typeset
_PRETTY = {"v_mps": "v", "omega_radps": r"\omega", "wheel_left_radps": r"\omega_L", "wheel_right_radps": r"\omega_R",
           "a_mps2": "a", "alpha_radps2": r"\alpha", "soc": r"\mathrm{SoC}", "voltage_v": "V", "current_a": "I"}


def _latex(job: ExportJob, force: bool) -> list[Path]:
    """LaTeX of the expression, with a legend of the inputs' names."""
    import sympy as sp

    syms = {n: sp.Symbol(n, real=True) for n in job.names}
    shown = {syms[n]: _PRETTY.get(n, r"\mathrm{" + n.replace("_", r"\_") + "}") for n in job.names}
    rhs = sp.latex(to_sympy(job.node, syms), symbol_names=shown, full_prec=False)
    legend = ", ".join(f"${shown[syms[n]]}$ = {n}" for n in job.names)
    return _write(job.output, f"% {legend}; numbers shown to 15 significant digits\nP = {rhs}\n", force)


WRITERS: dict[Target, Callable[[ExportJob, bool], list[Path]]] = {
    Target.casadi: _casadi, Target.function: _function, Target.c: _c, Target.matlab: _matlab,
    Target.sympy: _sympy, Target.latex: _latex, Target.numpy: _numpy}
