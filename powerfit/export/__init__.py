"""Export a power model as code in physical units — CasADi first, for the controller.

``to_casadi(model) -> casadi.Function`` and ``load_power_function(path)`` (model JSON or a
CasADi Function file) are what ``nav`` uses; ``export_model`` writes CasADi modules, C (CasADi
code generation), MATLAB/Octave, SymPy, LaTeX and NumPy.
"""

from __future__ import annotations

from powerfit.export.api import (
    Target,
    checked_node,
    export_model,
    load_function_file,
    load_power,
    load_power_function,
    power_jacobian,
    to_casadi,
)

__all__ = ["Target", "checked_node", "export_model", "load_function_file", "load_power", "load_power_function", "power_jacobian", "to_casadi"]
