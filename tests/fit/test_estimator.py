"""``PowerRegressor``: the fit stage as a scikit-learn estimator."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import powerfit


def _planted(n: int = 400, seed: int = 0) -> tuple[pd.DataFrame, np.ndarray]:
    rng = np.random.default_rng(seed)
    X = pd.DataFrame({"v_mps": rng.uniform(0, 0.2, n), "omega_radps": rng.uniform(-1, 1, n)})
    y = 6 + 8 * X["v_mps"].to_numpy() + 1.2 * np.abs(X["omega_radps"].to_numpy()) + rng.normal(0, 0.02, n)
    return X, y


def test_fit_predict_and_the_model_it_holds(tmp_path: Path) -> None:
    X, y = _planted()
    est = powerfit.PowerRegressor(time_limit_s=30.0, max_evaluations=100_000).fit(X, y)    # the same on a loaded machine
    assert est.score(X, y) > 0.99 and list(est.feature_names_in_) == ["v_mps", "omega_radps"]
    eq = est.equations_
    assert {"complexity", "loss", "score", "expression", "val_r2", "val_mse", "safe", "selected"} <= set(eq.columns)
    assert eq["selected"].sum() == 1 and eq["complexity"].is_monotonic_increasing
    # loss and score as PySR's: the training MSE, and minus its log's slope along the front
    front = est.model_.front
    assert eq["loss"].tolist() == [m["train"]["mse"] for m in front] and eq["score"].iloc[0] == 0.0
    k = int(np.argmax(eq["complexity"].to_numpy() > eq["complexity"].iloc[0]))
    slope = -(np.log(eq["loss"].iloc[k]) - np.log(eq["loss"].iloc[k - 1])) / (eq["complexity"].iloc[k] -
                                                                                eq["complexity"].iloc[k - 1])
    assert eq["score"].iloc[k] == pytest.approx(slope)
    assert eq["val_r2"].tolist() == [m["val"]["r2"] for m in front]
    assert {str(s) for s in est.sympy().free_symbols} <= {"v_mps", "omega_radps"}
    assert "v_{mps}" in est.latex()
    f = est.casadi()
    assert float(f(*[0.1 if f.name_in(i) == "v_mps" else 0.5 for i in range(f.n_in())])) == pytest.approx(
        6 + 0.8 + 0.6, abs=0.05)
    back = powerfit.load_model(est.save(tmp_path / "m.json"))
    assert np.allclose(back.predict(X), est.predict(X)) and back.score(X, y) == pytest.approx(est.score(X, y))


def test_arrays_get_positional_names_and_cross_validation_works() -> None:
    from sklearn.model_selection import cross_val_score

    X, y = _planted(300)
    est = powerfit.PowerRegressor(time_limit_s=1.5).fit(X.to_numpy(), y)
    assert est.model.inputs == ["x0", "x1"] and not hasattr(est, "feature_names_in_")
    scores = cross_val_score(powerfit.PowerRegressor(time_limit_s=1.5), X, y, cv=2)
    assert scores.min() > 0.95


def test_bad_input_is_a_clear_value_error() -> None:
    X, y = _planted(300)
    with pytest.raises(ValueError, match="at least 10 samples"):
        powerfit.PowerRegressor(time_limit_s=1.0).fit(X.iloc[:5], y[:5])
    bad = X.copy()
    bad.iloc[3, 0] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        powerfit.PowerRegressor(time_limit_s=1.0).fit(bad, y)
    with pytest.raises(Exception, match="not fitted"):
        powerfit.PowerRegressor().predict(X)


@pytest.mark.slow
def test_scikit_learn_estimator_checks() -> None:
    """Every check of ``check_estimator`` passes. scikit-learn itself skips those that compare two
    fits (pipeline consistency, ...) because the estimator is tagged non-deterministic: a
    time-budgeted search does more or less on a busier machine; and the array-API check, which
    needs SCIPY_ARRAY_API. Each of its 40 fits stops at 50 000 evaluations (a twentieth of a second
    on its tiny sets) rather than at the time limit's whole second."""
    from sklearn.utils.estimator_checks import check_estimator

    est = powerfit.PowerRegressor(time_limit_s=1.0, max_evaluations=50_000, max_complexity=12, threads=1)
    results = check_estimator(est, on_fail=None, on_skip=None)
    failed = [(r["check_name"], str(r["exception"])[:200]) for r in results if r["status"] == "failed"]
    assert not failed, failed
    skipped = {r["check_name"]: str(r["exception"]) for r in results if r["status"] == "skipped"}
    assert all("non deterministic" in why or "ARRAY_API" in why for why in skipped.values()), skipped
