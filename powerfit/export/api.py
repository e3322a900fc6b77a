"""Export a power model: CasADi (module or Function), C, MATLAB, SymPy, LaTeX, NumPy.

The normalisation is already folded into the model's ``expression`` (physical units), so
every target takes inputs in m/s, rad/s, … and returns watts. The safety check runs again
here, whatever the file says: an expression with a pole or a non-finite value inside its
envelope is refused unless ``allow_unsafe``.
"""

from __future__ import annotations

import re
import tempfile
from enum import StrEnum
from pathlib import Path
from typing import Any

from powerfit.core.errors import ExportError, PowerfitError
from powerfit.core.outputs import atomic_path, check_output, check_outputs, sha256_of
from powerfit.export.targets import casadi_expr, header_lines, matlab_code, python_code
from powerfit.model.expr import Node, to_sympy, variables
from powerfit.model.modelfile import PowerModel, load_model
from powerfit.model.power import PowerFunction
from powerfit.model.safety import check_safety

__all__ = ["Target", "checked_node", "export_model", "load_power", "load_power_function", "power_jacobian", "to_casadi"]


class Target(StrEnum):
    casadi = "casadi"
    function = "function"        # casadi.Function.save: an expression graph nav can load as data
    c = "c"
    matlab = "matlab"
    sympy = "sympy"
    latex = "latex"
    numpy = "numpy"


def checked_node(model: PowerModel, *, allow_unsafe: bool = False) -> Node:
    """The selected expression after a fresh safety check over the model's envelope."""
    if model.node is None:
        raise ExportError(f"{model.source}: no expression is selected; pick one with "
                          "`powerfit show MODEL --pick K -o OUT.json`")
    rep = check_safety(model.node, model.envelope, bound=100.0 * max(1.0, abs(float(model.doc["target"].get("max", 1.0)))))
    if not rep.safe and not allow_unsafe:
        first = next((r for r in rep.reasons if "pole" in r), rep.reasons[0])
        more = f" (and {len(rep.reasons) - 1} more problems)" if len(rep.reasons) > 1 else ""
        raise ExportError(f"{model.source}: refused — the expression is unsafe inside its envelope: {first}{more}; "
                          "pick a safe member (`powerfit show MODEL --pick K -o SAFE.json`), or export it anyway "
                          "with `powerfit export --allow-unsafe`")
    return model.node


def used_inputs(model: PowerModel, node: Node, *, all_inputs: bool = False) -> list[str]:
    """The inputs an exported function takes: the expression's variables, in the model's input
    order (``all_inputs``: every input of the model, for a controller that wants a fixed signature)."""
    if all_inputs:
        return list(model.inputs)
    used = variables(node)
    return [n for n in model.inputs if n in used]


def _clamped(model: PowerModel, syms: dict[str, Any], clamp: bool) -> dict[str, Any]:
    if not clamp:
        return syms
    import casadi as ca

    return {k: ca.fmin(ca.fmax(s, model.envelope[k][0]), model.envelope[k][1]) for k, s in syms.items()}


def to_casadi(model: PowerModel, *, clamp: bool = False, allow_unsafe: bool = False,
              smooth_abs: float | None = None, all_inputs: bool = False) -> Any:
    """``casadi.Function`` named after the target: one named scalar input per variable the
    expression uses (:func:`used_inputs`), one output.

    ``smooth_abs=ε`` (for controllers) differs from the model by at most ε per |·| term.
    """
    import casadi as ca

    node = checked_node(model, allow_unsafe=allow_unsafe)
    names = used_inputs(model, node, all_inputs=all_inputs)
    syms = {n: ca.SX.sym(n) for n in names}
    expr = casadi_expr(node, _clamped(model, syms, clamp), smooth_abs=smooth_abs)
    return ca.Function(model.target, [syms[n] for n in names], [expr], names, [model.target])


def power_jacobian(f: Any) -> Any:
    """Gradient of a scalar power function with respect to each input (one output per input)."""
    import casadi as ca

    ins = [ca.SX.sym(f.name_in(i)) for i in range(f.n_in())]
    out = f(*ins)
    grads = [ca.gradient(out, x) for x in ins]
    return ca.Function(f"{f.name()}_jacobian", ins, grads, [f.name_in(i) for i in range(f.n_in())],
                       [f"d{f.name_out(0)}_d{f.name_in(i)}" for i in range(f.n_in())])


#: The names a plain ``SXFunction.save`` file holds besides its inputs' and outputs': its class,
#: and the default values of its (unused) JIT options.
_PLAIN_TOKENS = {b"SXFunction", b"source", b"jit_tmp", b"shell", b"mtx"}
#: The serialized JIT options start with two flags (jit, jit_cleanup) right before this string.
_JIT_SERIALIZE = b"\x06\x00\x00\x00source"


def _decoded(path: Path) -> bytes:
    """The payload of a ``casadi.Function.save`` file (hex-like text, low nibble first)."""
    data = path.read_bytes().strip()
    if not data or len(data) % 2 or any(not 97 <= c <= 112 for c in data):
        raise ExportError(f"{path}: not a CasADi Function file (from `powerfit export --to function`)")
    return bytes((data[i] - 97) | ((data[i + 1] - 97) << 4) for i in range(0, len(data), 2))


def load_function_file(path: Path | str) -> Any:
    """A serialized CasADi ``SXFunction`` — an expression graph — checked before CasADi reads it.

    Deserialising can run code: an embedded ``External`` loads a shared library, and a Function
    saved with ``jit`` compiles (and its ``compiler``/``linker`` options run commands) as it
    loads. So the file must hold one SXFunction and nothing else — no embedded function of any
    class, only the names of its inputs and outputs (identifiers) and the JIT options' defaults —
    with its ``jit`` flag off.
    """
    import casadi as ca

    from powerfit.model.modelfile import check_name

    path = Path(path)
    if not path.is_file():
        raise ExportError(f"{path}: no such CasADi Function file")
    raw = _decoded(path)
    toks = re.findall(rb"[A-Za-z_][A-Za-z_0-9]{2,}", raw)
    if not toks or toks[0] != b"SXFunction" or raw.count(b"SXFunction") != 1:
        raise ExportError(f"{path}: not a plain CasADi SXFunction; export one with "
                          "`powerfit export MODEL.json --to function`")
    where = raw.find(_JIT_SERIALIZE)
    if where < 2 or raw.count(_JIT_SERIALIZE) != 1 or raw[where - 2] != 0:
        raise ExportError(f"{path}: refused — the Function is saved with JIT compilation, which runs a compiler "
                          "as it loads; export it again with `powerfit export --to function`")
    for tok in {t for t in toks if t not in _PLAIN_TOKENS}:
        name = tok.decode(errors="replace")
        try:
            check_name(name, str(path))
        except PowerfitError as err:
            raise ExportError(f"{path}: refused — it names {name[:30]!r}, which is neither an input or output "
                              "name nor part of a plain SXFunction") from err
        if name.endswith(("Function", "Internal", "External")) or name in ("linker", "compiler", "Callback"):
            raise ExportError(f"{path}: refused — it embeds {name[:30]!r}, which can load or compile code")
    try:
        f = ca.Function.load(str(path))
    except RuntimeError as err:
        raise ExportError(f"{path}: CasADi cannot read it ({str(err).splitlines()[-1][:120]})") from err
    if not f.is_a("SXFunction") or f.n_out() != 1 or f.size1_out(0) * f.size2_out(0) != 1:
        raise ExportError(f"{path}: a power function is an SXFunction with one scalar output")
    return f


def _refuse_code(path: Path) -> None:
    if path.suffix in (".py", ".so", ".c", ".m"):
        raise ExportError(f"{path}: an exported module is code and is never loaded; pass the model JSON, or "
                          "a CasADi Function file from `powerfit export MODEL.json --to function -o F.casadi`")


def load_power_function(path: Path | str, *, clamp: bool = False, smooth_abs: float | None = None) -> Any:
    """A CasADi power function from a model JSON (parsed as data, safety-checked) or a CasADi
    Function file (``.casadi``, from ``export --to function``: an expression graph, loaded only
    after a check that it carries no code). Exported Python modules are code and are refused."""
    path = Path(path)
    if path.suffix == ".casadi":
        return load_function_file(path)
    _refuse_code(path)
    return to_casadi(load_model(path), clamp=clamp, smooth_abs=smooth_abs)


def load_power(path: Path | str) -> PowerFunction:
    """The :class:`~powerfit.model.power.PowerFunction` of a model JSON or a ``.casadi`` file:
    read and checked once, its exact and controller copies built from one parse. A ``.casadi``
    file carries no envelope nor validation (its band is the assumed ±10 %)."""
    from powerfit.model.modelfile import bundled_platform
    from powerfit.model.power import CONTROLLER_SMOOTH_ABS, PowerFunction, energy_band

    path = Path(path)
    if path.suffix == ".casadi":
        f = load_function_file(path)
        return PowerFunction(f, f, tuple(f.name_in()), {}, energy_band(None), path, sha256_of(path),
                             bundled_platform(path))
    _refuse_code(path)
    model = load_model(path)
    exact = to_casadi(model, clamp=True)
    names = tuple(exact.name_in())
    doc = dict(model.doc)
    named = doc.get("platform")
    platform = named if isinstance(named, str) else bundled_platform(path)
    return PowerFunction(exact, to_casadi(model, clamp=True, smooth_abs=CONTROLLER_SMOOTH_ABS), names,
                         {n: (float(model.envelope[n][0]), float(model.envelope[n][1])) for n in names
                          if n in model.envelope}, energy_band(doc), path, sha256_of(path), platform)


def _write(path: Path, text: str, force: bool) -> None:
    with atomic_path(path, force=force) as tmp:
        tmp.write_text(text)


def export_model(model_path: Path | str, target: Target | str, output: Path | str, *, force: bool = False,
                 clamp: bool = False, allow_unsafe: bool = False, all_inputs: bool = False) -> list[Path]:
    """Write ``target`` code for the model at ``model_path``; returns the files written. The code
    takes the inputs the expression uses, in the model's order (``all_inputs``: all of them)."""
    target = Target(target)
    model_path, output = Path(model_path), Path(output)
    if clamp and target in (Target.sympy, Target.latex):
        raise ExportError(f"--clamp saturates the inputs of code that runs; {target.value} is a formula — drop --clamp "
                          "or export to casadi, function, c, numpy or matlab")
    outs = [output.with_suffix(".c"), output.with_suffix(".h")] if target is Target.c else [output]
    check_outputs(outs, force=force, inputs=[model_path])
    model = load_model(model_path)
    node = checked_node(model, allow_unsafe=allow_unsafe)
    sha = sha256_of(model_path)
    head = header_lines(model, model_path, sha)
    names = used_inputs(model, node, all_inputs=all_inputs)
    envelope = {n: model.envelope[n] for n in names if n in model.envelope}
    if target is Target.c:
        outs = [output.with_suffix(".c"), output.with_suffix(".h")]
        for p in outs:
            check_output(p, force=force)
        f = to_casadi(model, clamp=clamp, allow_unsafe=allow_unsafe, all_inputs=all_inputs)
        jac = power_jacobian(f)
        import casadi as ca

        with tempfile.TemporaryDirectory(prefix="powerfit-codegen-") as work:
            gen = ca.CodeGenerator("pf_codegen.c", {"with_header": True})
            gen.add(f)
            gen.add(jac)
            gen.generate(f"{work}/")                # CasADi writes pf_codegen.c and .h into work/
            body = (Path(work) / "pf_codegen.c").read_text().replace('#include "pf_codegen.h"',
                                                                       f'#include "{outs[1].name}"')
            _write(outs[0], "/* " + "\n * ".join(head) + "\n */\n" + body, force)
            _write(outs[1], (Path(work) / "pf_codegen.h").read_text(), force)
        return outs
    check_output(output, force=force)
    if target is Target.function:
        f = to_casadi(model, clamp=clamp, allow_unsafe=allow_unsafe, all_inputs=all_inputs)
        with atomic_path(output, force=force) as tmp:
            f.save(str(tmp))
        return [output]
    if target is Target.casadi:
        body = python_code(node, "ca")
        clamp_lines = [f"    {n} = ca.fmin(ca.fmax({n}, {lo!r}), {hi!r})" for n, (lo, hi) in envelope.items()] if clamp else []
        text = "\n".join([
            '"""Power model exported by powerfit for CasADi (physical units in, watts out).', "",
            *head, "", "Needs only casadi. `power_function()` returns a casadi.Function named "
            f"'{model.target}' with inputs {', '.join(names)}; `power_jacobian()` its gradient.", '"""', "",
            "import casadi as ca", "",
            f"INPUTS = {tuple(names)!r}", f"ENVELOPE = {envelope!r}", f"CLAMPED = {clamp!r}", "", "",
            f"def _expr({', '.join(names)}):", *clamp_lines, f"    return {body}", "", "",
            "def power_function() -> ca.Function:",
            "    syms = [ca.SX.sym(n) for n in INPUTS]",
            f"    return ca.Function({model.target!r}, syms, [_expr(*syms)], list(INPUTS), [{model.target!r}])", "", "",
            "def power_jacobian() -> ca.Function:",
            "    syms = [ca.SX.sym(n) for n in INPUTS]",
            "    out = _expr(*syms)",
            f"    return ca.Function({model.target + '_jacobian'!r}, syms, [ca.gradient(out, s) for s in syms], list(INPUTS),",
            f"                       ['d{model.target}_d' + n for n in INPUTS])", ""])
    elif target is Target.numpy:
        body = python_code(node, "np")
        clamp_lines = [f"    {n} = np.clip({n}, {lo!r}, {hi!r})" for n, (lo, hi) in envelope.items()] if clamp else []
        text = "\n".join(['"""Power model exported by powerfit as a vectorised NumPy function.', "", *head, '"""', "",
                          "import numpy as np", "", f"INPUTS = {tuple(names)!r}", "", "",
                          f"def {model.target}({', '.join(names)}):",
                          f'    """{model.target} [W] from arrays (broadcast) of {", ".join(names)}."""',
                          *[f"    {n} = np.asarray({n}, dtype=float)" for n in names], *clamp_lines,
                          "    with np.errstate(all='ignore'):", f"        return {body}", ""])
    elif target is Target.matlab:
        fname = output.stem
        if not fname.isidentifier():
            raise ExportError(f"{output}: a MATLAB function file needs a name that is a valid identifier")
        clamp_lines = [f"{n} = min(max({n}, {lo!r}), {hi!r});" for n, (lo, hi) in envelope.items()] if clamp else []
        text = "\n".join([f"function P = {fname}({', '.join(names)})",
                          *[f"% {h}" for h in head], "% Element-wise: inputs may be arrays of one size.",
                          *clamp_lines, f"P = {matlab_code(node)};", "end", ""])
    elif target is Target.sympy:
        import sympy as sp

        text = sp.srepr(to_sympy(node)) + "\n"
    else:
        import sympy as sp

        pretty = {"v_mps": "v", "omega_radps": r"\omega", "wheel_left_radps": r"\omega_L",
                  "wheel_right_radps": r"\omega_R", "a_mps2": "a", "alpha_radps2": r"\alpha",
                  "soc": r"\mathrm{SoC}", "voltage_v": "V", "current_a": "I"}
        syms = {n: sp.Symbol(n, real=True) for n in names}
        shown = {syms[n]: pretty.get(n, r"\mathrm{" + n.replace("_", r"\_") + "}") for n in names}
        rhs = sp.latex(to_sympy(node, syms), symbol_names=shown, full_prec=False)
        legend = ", ".join(f"${shown[syms[n]]}$ = {n}" for n in names)
        text = f"% {legend}; numbers shown to 15 significant digits\nP = {rhs}\n"
    _write(output, text, force)
    return [output]
