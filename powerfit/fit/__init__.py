"""Fit a power model by symbolic regression — the thesis's Eureqa step, offline.

``fit_model(table, settings) -> dict``: a Pareto front of expressions (pyoperon by default,
PySR where Julia exists), each scored on train and validation rows (R², MSE, MAE, max
error, MAPE), timed, and checked for controller safety over the operating envelope; one is
selected; baselines (linear, polynomial ridge, MLP, gradient boosting) are reported beside.
"""

from __future__ import annotations

from powerfit.fit.engines import DEFAULT_OPERATORS, OPERATORS, EngineName, parse_operators
from powerfit.fit.search import SELECTION_RULE, ChunkReport, FitSettings, Normalize, baselines_of, fit_model, select
from powerfit.model.modelfile import PowerModel, load_model, save_model

__all__ = ["DEFAULT_OPERATORS", "OPERATORS", "SELECTION_RULE", "ChunkReport", "EngineName", "FitSettings", "Normalize",
           "PowerModel", "baselines_of", "fit_model", "load_model", "parse_operators", "save_model", "select"]
