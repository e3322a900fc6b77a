"""``PowerRegressor``: the fit stage as a scikit-learn estimator, as PySR's ``PySRRegressor`` is.

``fit(X, y)`` runs the symbolic-regression search of :func:`powerfit.fit.fit_model` on a
DataFrame (its column names become the expression's variables) or an array (``x0``, ``x1``, …);
``predict``, ``score`` (R²), ``get_params``/``set_params`` and cloning behave as scikit-learn's
tools expect, so it works in ``cross_val_score`` and pipelines. After the fit:
``equations_`` is the front as a DataFrame, ``sympy()``, ``latex()`` and ``casadi()`` give the
selected (or any) member, ``save()`` writes the model file, and :func:`load_model` reads one
back into the same object. A model file is data: loading it parses a whitelisted expression.

This module composes the fit and export stages, like :mod:`powerfit.mission`; no stage imports it.
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.utils.validation import check_is_fitted, validate_data

from powerfit.core import columns as C
from powerfit.core.table import Table
from powerfit.model.modelfile import PowerModel, check_name, model_from_dict

__all__ = ["MIN_SAMPLES", "PowerRegressor", "load_model"]

#: Fewest rows a fit takes here (7 train, 3 validation); the CLI's ``fit`` asks for 50.
MIN_SAMPLES = 10


class PowerRegressor(RegressorMixin, BaseEstimator):
    """Symbolic regression of a power model (pyoperon by default).

    Parameters mirror :class:`powerfit.fit.FitSettings`: ``time_limit_s`` (the whole fit's
    wall-clock budget), ``max_evaluations`` (a budget of evaluations as well, which does not
    depend on the machine's speed; at least 50 000), ``max_complexity`` (nodes), ``operators``,
    ``engine``, ``seed``, ``threads``, ``baselines`` (also fit linear/polynomial/MLP/boosting references, reported in
    the model file), ``target`` (the output's name). Rows are split into training and validation
    blocks in order (``val_frac`` 0.3 of each), so pass rows in time order; the member chosen is
    the simplest whose validation error is not significantly worse than the best's.
    """

    def __init__(self, time_limit_s: float = 10.0, max_complexity: int = 40, operators: tuple[str, ...] | None = None,
                 engine: str = "operon", seed: int = 0, threads: int = 2, baselines: bool = False,
                 target: str = C.POWER, max_evaluations: int | None = None) -> None:
        self.time_limit_s = time_limit_s
        self.max_evaluations = max_evaluations
        self.max_complexity = max_complexity
        self.operators = operators
        self.engine = engine
        self.seed = seed
        self.threads = threads
        self.baselines = baselines
        self.target = target

    # -- scikit-learn --------------------------------------------------------------------
    def fit(self, X: Any, y: Any = None) -> PowerRegressor:
        """Fit on ``X`` (DataFrame or array) and ``y``; or on a training table from
        :func:`powerfit.ingest_logs` with ``y`` None — its own validation runs, the thesis's inputs
        that it holds, and ``target`` as the output."""
        if isinstance(X, Table):
            if y is not None:
                raise ValueError("fit(table) takes the target from the table; pass y=None (or a DataFrame and y)")
            return self._fit_table(X, "the training table")
        Xa, ya = validate_data(self, X, y, y_numeric=True, dtype=np.float64)
        names = _feature_names(X, Xa.shape[1])
        n = Xa.shape[0]
        if n < MIN_SAMPLES:
            raise ValueError(f"PowerRegressor needs at least {MIN_SAMPLES} samples to fit and validate; "
                             f"got {n} sample{'' if n == 1 else 's'}")
        frame = pd.DataFrame(Xa, columns=names)
        frame[self.target] = ya
        frame[C.T] = np.arange(len(frame), dtype=float)
        return self._fit_table(Table(frame, {}), "PowerRegressor.fit", tuple(names))

    def _fit_table(self, table: Table, source: str, features: tuple[str, ...] | None = None) -> PowerRegressor:
        from powerfit.fit import FitSettings, fit_model
        from powerfit.fit.engines import EngineName

        kw: dict[str, Any] = {} if self.operators is None else {"operators": tuple(self.operators)}
        settings = FitSettings(target=self.target, features=features, max_complexity=self.max_complexity,
                               time_limit_s=self.time_limit_s, max_evaluations=self.max_evaluations,
                               seed=self.seed, threads=self.threads, engine=EngineName(self.engine),
                               baselines=self.baselines, min_rows=MIN_SAMPLES, **kw)
        doc = fit_model(table, settings, source=source)
        for w in doc["coverage"]["warnings"]:     # a regime the held-out runs hold and training barely shows
            warnings.warn(f"{source}: {w}", UserWarning, stacklevel=3)
        self.model_ = model_from_dict(doc, source)
        self._names = list(self.model_.inputs)
        self._from_table = features is None
        if features is None:                  # a table: the inputs are the columns the search used
            self.n_features_in_ = len(self._names)
            self.feature_names_in_ = np.asarray(self._names, dtype=object)
        return self

    def plot(self, table: Table, path: Path | str, *, force: bool = False) -> Path:
        """The fit figure (front against the baselines, predicted against measured power over the
        table's validation time, residuals) as a PNG."""
        from powerfit.fit.plot import plot_fit

        check_is_fitted(self, "model_")
        plot_fit(dict(self.model_.doc), table, path, force=force)
        return Path(path)

    def predict(self, X: Any) -> np.ndarray:
        """Power for each row of ``X``; a training table, or a DataFrame holding a table-fitted
        model's inputs among other columns, is read by column name."""
        check_is_fitted(self, "model_")
        if isinstance(X, Table):
            X = X.frame
        if getattr(self, "_from_table", False) and isinstance(X, pd.DataFrame):
            missing = [n for n in self._names if n not in X.columns]
            if missing:
                raise ValueError(f"X lacks the model's input(s) {', '.join(missing)}")
            X = X[self._names]
        Xa = validate_data(self, X, reset=False, dtype=np.float64)
        cols = {n: Xa[:, i] for i, n in enumerate(self.model_.inputs)}
        return self.model_.predict(cols)

    def __sklearn_tags__(self) -> Any:
        tags = super().__sklearn_tags__()
        tags.non_deterministic = True          # a time-budgeted search: more or less of it on a busier machine
        return tags

    # -- the model -----------------------------------------------------------------------
    @property
    def equations_(self) -> pd.DataFrame:
        """The front: one row per member, simplest first, the selected one marked.

        ``loss`` and ``score`` mean what PySR's do: the training MSE, and the drop in log loss per
        unit of complexity from the simpler member before (0 for the first). The held-out metrics
        are the ``val_*`` columns (``val_r2``, ``val_mse``, ...): the selection judges by those."""
        check_is_fitted(self, "model_")
        sel = self.model_.selected
        rows = []
        prev: tuple[float, float] | None = None
        for k, m in enumerate(self.model_.front):
            mse = m.get("train", m["val"])["mse"]
            loss, size = (float("nan") if mse is None else float(mse)), float(m["complexity"])
            score = 0.0 if prev is None or size <= prev[1] or not (loss > 0 and prev[0] > 0) else \
                -(np.log(loss) - np.log(prev[0])) / (size - prev[1])
            prev = (loss, size)
            rows.append({"complexity": m["complexity"], "loss": loss, "score": float(score),
                         "expression": m["expression"], "val_r2": m["val"]["r2"], "val_mse": m["val"]["mse"],
                         "val_mae": m["val"]["mae"], "val_nmae": m["val"].get("nmae"),
                         "val_max_error": m["val"]["max_error"], "safe": m["safety"]["safe"], "selected": k == sel})
        return pd.DataFrame(rows)

    def _node(self, index: int | None) -> Any:
        check_is_fitted(self, "model_")
        if index is None:
            if self.model_.node is None:
                raise ValueError("no member is selected (none is safe); name one: sympy(index=K)")
            return self.model_.node
        return self.model_.member_node(index)

    def sympy(self, index: int | None = None) -> Any:
        """The selected member (or ``index``) as a SymPy expression in the input names."""
        from powerfit.model.expr import to_sympy

        return to_sympy(self._node(index))

    def latex(self, index: int | None = None, digits: int = 4) -> str:
        """LaTeX of the member, constants to ``digits`` significant digits."""
        import sympy as sp

        from powerfit.model.expr import to_sympy_rounded

        return str(sp.latex(to_sympy_rounded(self._node(index), digits)))

    def casadi(self, *, clamp: bool = False) -> Any:
        """The selected member as a ``casadi.Function`` (the inputs it uses, named), safety-checked."""
        from powerfit.export import to_casadi

        check_is_fitted(self, "model_")
        return to_casadi(self.model_, clamp=clamp)

    def save(self, path: Path | str, *, force: bool = False) -> Path:
        """Write the model file (`powerfit show`, `export` and `nav --model` read it)."""
        from powerfit.core.errors import OutputExistsError
        from powerfit.model.modelfile import save_model

        check_is_fitted(self, "model_")
        try:
            save_model(self.model_.doc, Path(path), force=force)
        except OutputExistsError as err:          # (the CLI's words name its option; a script's, the argument)
            raise OutputExistsError(f"{path}: the file exists; pass force=True to overwrite it") from err
        return Path(path)

    @property
    def model(self) -> PowerModel:
        check_is_fitted(self, "model_")
        return self.model_


def _feature_names(X: Any, n: int) -> list[str]:
    """A DataFrame's column names where they can be an expression's variables, else x0, x1, …"""
    cols = getattr(X, "columns", None)
    if cols is not None and len(cols) == n:
        try:
            for c in cols:
                check_name(str(c))
            if all(isinstance(c, str) for c in cols):
                return [str(c) for c in cols]
        except Exception:           # a name generated code cannot carry: positional names instead
            pass
    return [f"x{i}" for i in range(n)]


def load_model(path: Path | str) -> PowerRegressor:
    """A model file (from ``powerfit fit`` or :meth:`PowerRegressor.save`) as a fitted
    :class:`PowerRegressor`."""
    from powerfit.model.modelfile import load_model as _load

    model = _load(path)
    settings = model.doc.get("settings", {})
    est = PowerRegressor(time_limit_s=float(settings.get("time_limit_s", 10.0)),
                         max_complexity=int(settings.get("max_complexity", 40)), seed=int(model.doc["engine"].get("seed", 0)),
                         target=model.target, max_evaluations=settings.get("max_evaluations"))
    est.model_ = model
    est._names = list(model.inputs)
    est.n_features_in_ = len(model.inputs)
    est._from_table = not all(n.startswith("x") and n[1:].isdigit() for n in model.inputs)
    if est._from_table:
        est.feature_names_in_ = np.asarray(model.inputs, dtype=object)
    return est
