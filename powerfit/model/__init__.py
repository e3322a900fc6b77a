"""The power model as data — the seam between ``fit`` and ``export``/``nav``.

:mod:`.expr` the whitelist expression parser (no ``eval``, exact round trip), :mod:`.safety`
the controller-safety checks fit and export share, :mod:`.modelfile` the versioned model file.
"""

from __future__ import annotations

from powerfit.model.expr import Node, evaluate, parse, to_string
from powerfit.model.modelfile import DEFAULT_MODEL, MODEL_SCHEMA_VERSION, PowerModel, load_model, save_model
from powerfit.model.safety import check_safety

__all__ = ["DEFAULT_MODEL", "MODEL_SCHEMA_VERSION", "Node", "PowerModel", "check_safety", "evaluate", "load_model",
           "parse", "save_model", "to_string"]
