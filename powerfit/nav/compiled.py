"""CasADi functions compiled to C once per machine and cached (``--jit``).

CasADi's own ``jit`` option compiles on every construction (several seconds for the fast
profile's Hessian). Here the generated C source is hashed; the shared library lives in the
cache under that hash, so a second process — the next ``powerfit nav``, each experiment
worker — loads it in milliseconds. The library is written to a temporary name and renamed,
so concurrent processes never load a half-written file.

Cache folder: ``$POWERFIT_CACHE_DIR`` or ``~/.cache/powerfit``, subfolder ``casadi``.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from pathlib import Path
from typing import Any

from powerfit.core.errors import ConfigError, ToolchainError

__all__ = ["cache_dir", "compile_source", "compiled_functions", "compiled_nlpsol"]

OPTIMISE = "-O1"          # -O2 takes twice as long to compile the fast profile's Hessian for little gain


def cache_dir() -> Path:
    root = os.environ.get("POWERFIT_CACHE_DIR") or Path.home() / ".cache" / "powerfit"
    return Path(root) / "casadi"


def compile_source(source: str, stem: str) -> Path:
    """The shared library of C ``source`` from the cache, compiling it (gcc) the first time."""
    import casadi as ca

    from powerfit.core.ccompile import compile_c

    key = hashlib.sha256(f"{source}\0{ca.CasadiMeta.version()}\0{OPTIMISE}".encode()).hexdigest()[:20]
    folder = cache_dir()
    lib = folder / f"{stem}_{key}.so"
    if lib.exists():
        return lib
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise ConfigError(f"jit: cannot create the cache folder {folder} ({err.strerror}); "
                          "set POWERFIT_CACHE_DIR to a writable folder or drop --jit") from err
    with tempfile.TemporaryDirectory(dir=folder) as tmp:
        src, out = Path(tmp) / f"{stem}.c", Path(tmp) / f"{stem}.so"
        src.write_text(source)
        try:
            compile_c(src, out, optimise=OPTIMISE)
        except ToolchainError as err:
            raise ConfigError(f"jit: {err}; or drop --jit") from err
        os.replace(out, lib)
    return lib


def _library(stem: str, functions: list[Any]) -> str:
    import casadi as ca

    with tempfile.TemporaryDirectory() as tmp:
        cg = ca.CodeGenerator(f"{stem}.c")
        for f in functions:
            cg.add(f)
        source = Path(cg.generate(tmp + os.sep)).read_text()
    return str(compile_source(source, stem))


def compiled_nlpsol(name: str, plugin: str, solver: Any, opts: dict[str, Any]) -> Any:
    """``solver`` (an nlpsol) rebuilt on its NLP functions (objective, constraints, their
    derivatives, the Hessian of the Lagrangian) compiled to C."""
    import casadi as ca

    lib = _library(f"{name}_nlp", [solver.oracle(), *(solver.get_function(f) for f in solver.get_function())])
    return ca.nlpsol(name, plugin, lib, opts)


def compiled_functions(stem: str, functions: list[Any]) -> list[Any]:
    """CasADi ``functions`` compiled together to C, loaded back as externals (same names, same calls)."""
    import casadi as ca

    lib = _library(stem, functions)
    return [ca.external(f.name(), lib) for f in functions]
