"""Export a power model as code in physical units — CasADi first, for the controller.

``to_casadi(model) -> casadi.Function`` and ``load_power_function(path)`` (model JSON or an
exported module) are what ``nav`` uses; ``export_model`` writes CasADi modules, C (CasADi
code generation), MATLAB/Octave, SymPy, LaTeX and NumPy.
"""

from __future__ import annotations

from powerfit.export.api import Target, checked_node, compile_c, export_model, load_power_function, power_jacobian, to_casadi

__all__ = ["Target", "checked_node", "compile_c", "export_model", "load_power_function", "power_jacobian", "to_casadi"]
