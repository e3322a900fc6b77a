"""Compiling generated C (CasADi code generation) into a shared library with gcc.

Used by ``powerfit export --to c`` and by the NMPC's ``--jit`` cache.
"""

from __future__ import annotations

import subprocess
from pathlib import Path

from powerfit.core.errors import ToolchainError

__all__ = ["compile_c"]


def compile_c(c_file: Path, lib: Path, *, optimise: str = "-O2") -> None:
    """Compile generated C into a shared library (gcc), for ``casadi.external``."""
    import shutil

    gcc = shutil.which("gcc")
    if gcc is None:
        raise ToolchainError(f"{c_file}: no C compiler (gcc) on PATH; install gcc")
    r = subprocess.run([gcc, optimise, "-shared", "-fPIC", str(c_file), "-o", str(lib), "-lm"],
                       check=False, capture_output=True, text=True)
    if r.returncode != 0:
        raise ToolchainError(f"{c_file}: gcc failed: {r.stderr.strip().splitlines()[-1] if r.stderr.strip() else r.returncode}")
