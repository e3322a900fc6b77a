"""Export a power model: CasADi (module or Function), C, MATLAB, SymPy, LaTeX, NumPy.

The normalisation is already folded into the model's ``expression`` (physical units), so
every target takes inputs in m/s, rad/s, … and returns watts. The safety check runs again
here, whatever the file says: an expression with a pole or a non-finite value inside its
envelope is refused unless ``allow_unsafe``.
"""

from __future__ import annotations

import re
from enum import StrEnum
from pathlib import Path
from typing import Any

from powerfit.core.errors import ExportError, PowerfitError
from powerfit.core.outputs import check_outputs, sha256_of
from powerfit.export.targets import casadi_expr, header_lines
from powerfit.model.expr import Node, variables
from powerfit.model.modelfile import PowerModel, load_model
from powerfit.model.power import PowerFunction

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
    rep = model.safety(model.node)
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


def _strings(raw: bytes) -> list[bytes]:
    """Every string of three characters or more that CasADi's serialiser wrote: a 4-byte
    little-endian length, then that many characters (those of an identifier or a path, all a
    power function names; every CasADi class name is three letters or more). A shorter run of
    letters after bytes that read as its length is as likely a number's bytes."""
    out = []
    for m in re.finditer(rb"[A-Za-z_][A-Za-z0-9_./-]{2,}", raw):
        start, end = m.start(), m.end()
        for i in range(start, end - 2):        # the string may begin inside the run (length bytes that print)
            if i >= 4 and int.from_bytes(raw[i - 4:i], "little") == end - i:
                out.append(raw[i:end])
                break
    return out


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
    for name_b in _strings(raw):
        # a CasADi class is named in CamelCase where its serialisation starts (Interpolant, Map,
        # Nlpsol ...), and every class but SXFunction can load a plugin or call another Function;
        # the names a power function holds (inputs, output, function, JIT defaults) are snake_case
        if name_b not in _PLAIN_TOKENS and not re.fullmatch(rb"[a-z_][a-z0-9_]*", name_b):
            raise ExportError(f"{path}: refused — it embeds {name_b[:30].decode(errors='replace')!r}, which is not "
                              "a name a plain power SXFunction holds (another CasADi class can load or compile "
                              "code); export it again with `powerfit export --to function`")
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
    from powerfit.model.power import (
        CONTROLLER_SMOOTH_ABS,
        PowerFunction,
        energy_band,
        training_regimes,
        validation_residuals,
    )

    path = Path(path)
    if path.suffix == ".casadi":
        f = load_function_file(path)
        return PowerFunction(f, f, tuple(f.name_in()), {}, energy_band(None), path, sha256_of(path),
                             bundled_platform(path), terrains=_terrains(f.name_in()))
    _refuse_code(path)
    model = load_model(path)
    exact = to_casadi(model, clamp=True)
    names = tuple(exact.name_in())
    doc = dict(model.doc)
    named = doc.get("platform")
    recorded: dict[str, Any] = named if isinstance(named, dict) else {}
    platform = recorded.get("name") or bundled_platform(path)
    raw_inputs: Any = doc.get("inputs") or []
    inputs: list[dict[str, Any]] = [i for i in raw_inputs if isinstance(i, dict)]
    return PowerFunction(exact, to_casadi(model, clamp=True, smooth_abs=CONTROLLER_SMOOTH_ABS), names,
                         {n: (float(model.envelope[n][0]), float(model.envelope[n][1])) for n in names
                          if n in model.envelope}, energy_band(doc), path, sha256_of(path), platform,
                         recorded.get("sha256"), _terrains(str(i.get("name", "")) for i in inputs),
                         validation_residuals(doc), training_regimes(doc))


def _terrains(names: Any) -> tuple[str, ...]:
    """The terrains that ``terrain_<name>`` input names tell apart."""
    from powerfit.core.columns import TERRAIN_PREFIX

    return tuple(str(n)[len(TERRAIN_PREFIX):] for n in names if str(n).startswith(TERRAIN_PREFIX))


def export_model(model_path: Path | str, target: Target | str, output: Path | str, *, force: bool = False,
                 clamp: bool = False, allow_unsafe: bool = False, all_inputs: bool = False) -> list[Path]:
    """Write ``target`` code for the model at ``model_path``; returns the files written. The code
    takes the inputs the expression uses, in the model's order (``all_inputs``: all of them).
    Each target is one writer of :data:`powerfit.export.writers.WRITERS`."""
    from powerfit.export.writers import WRITERS, ExportJob, outputs_of

    target = Target(target)
    model_path, output = Path(model_path), Path(output)
    if clamp and target in (Target.sympy, Target.latex):
        raise ExportError(f"--clamp saturates the inputs of code that runs; {target.value} is a formula — drop --clamp "
                          "or export to casadi, function, c, numpy or matlab")
    check_outputs(outputs_of(target, output), force=force, inputs=[model_path])
    model = load_model(model_path)
    node = checked_node(model, allow_unsafe=allow_unsafe)
    names = used_inputs(model, node, all_inputs=all_inputs)
    job = ExportJob(model, node, names, {n: model.envelope[n] for n in names if n in model.envelope},
                    header_lines(model, model_path, sha256_of(model_path)), output, clamp, allow_unsafe, all_inputs)
    return WRITERS[target](job, force)
