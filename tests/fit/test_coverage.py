"""A fit reports which operating regimes its training and held-out rows cover, and warns where
the held-out rows hold a regime the training rows barely show."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from powerfit.core import columns as C
from powerfit.core.table import Table
from powerfit.fit import FitSettings, fit_model
from powerfit.fit.coverage import REGIMES, coverage, coverage_warnings, regimes
from tests.clirun import here as cli


def test_regimes_from_the_onset_columns_and_the_speed() -> None:
    f = pd.DataFrame({C.MOVING: [0.1, 0.9, 0.9, 1.0, 0.4], C.TURNING: [0.9, 0.2, 0.8, 1.0, 0.0],
                      C.V: [0.0, 0.3, 0.3, 0.005, 0.0]})
    labels = regimes(f)
    assert labels is not None
    assert [REGIMES[k] for k in labels] == ["standing", "driving straight", "turning while driving",
                                            "turning in place", "standing"]
    assert regimes(pd.DataFrame({C.V: [0.1]})) is None                 # no onset columns (a drone): no report


def test_a_regime_short_in_training_is_named_and_one_in_proportion_is_not() -> None:
    labels = np.array([0] * 2 + [1] * 98 + [0] * 20 + [1] * 80)
    train = np.arange(200) < 100
    cov = coverage(labels, train)
    assert cov[0] == {"regime": "standing", "train_rows": 2, "train_share": 0.02, "val_rows": 20, "val_share": 0.2}
    (w,) = coverage_warnings(cov)
    assert "20.0% of their rows standing (20 rows)" in w and "2.0% (2 rows)" in w and "ingest --seed" in w
    even = np.array([0] * 10 + [1] * 90 + [0] * 20 + [1] * 80)       # 10 % against 20 %: enough to learn from
    assert coverage_warnings(coverage(even, train)) == []


def _parked_in_validation(n: int = 1200, seed: int = 0) -> pd.DataFrame:
    """Training rows that all drive; held-out rows that stand still for a quarter of the time."""
    rng = np.random.default_rng(seed)
    val = np.arange(n) % 10 >= 7
    standing = val & (rng.random(n) < 0.25)
    v = np.where(standing, 0.0, rng.uniform(0.05, 0.22, n))
    w = np.where(standing, 0.0, rng.uniform(-1, 1, n))
    return pd.DataFrame({C.V: v, C.OMEGA: w, C.MOVING: np.where(standing, 0.0, 1.0),
                         C.TURNING: np.tanh((w / C.ONSET_RATE_RADPS) ** 2),
                         C.POWER: np.where(standing, 4.0, 6.0 + 20.0 * v**2 + 0.8 * w**2),
                         C.SPLIT: np.where(val, "val", "train")})


@pytest.fixture(scope="module")
def parked_fit() -> dict:
    return fit_model(Table(_parked_in_validation(), {}), FitSettings(features=(C.V, C.OMEGA), time_limit_s=3,
                                                                     baselines=False))


def test_the_fit_reports_the_regimes_and_warns_of_one_only_the_held_out_rows_show(parked_fit: dict) -> None:
    frame, doc = _parked_in_validation(), parked_fit
    cov = {r["regime"]: r for r in doc["coverage"]["regimes"]}
    val = frame[C.SPLIT] == "val"
    assert cov["standing"]["train_rows"] == 0
    assert cov["standing"]["val_rows"] == int((val & (frame[C.MOVING] == 0)).sum()) > 0.15 * val.sum()
    assert sum(r["train_rows"] + r["val_rows"] for r in cov.values()) == len(frame)
    (w,) = doc["coverage"]["warnings"]
    assert "standing" in w
    plain = frame.drop(columns=[C.MOVING, C.TURNING])
    doc = fit_model(Table(plain, {}), FitSettings(features=(C.V, C.OMEGA), time_limit_s=3, baselines=False))
    assert doc["coverage"] == {"regimes": [], "warnings": []}


def test_powerfit_fit_prints_the_warning_and_still_writes_the_model(tmp_path: Path) -> None:
    _parked_in_validation().to_csv(tmp_path / "t.csv", index=False)
    r = cli("fit", "t.csv", "-o", "m.json", "--features", "v_mps,omega_radps", "--time-limit", "3", "--no-baselines",
            cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "warning: the held-out rows spend" in r.stderr
    assert "a training run that spends time standing" in " ".join(r.stderr.split())    # wrapped, not cut
    assert json.loads((tmp_path / "m.json").read_text())["coverage"]["warnings"]
    r = cli("show", "m.json", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    shown = " ".join(r.stdout.split())
    assert "regimes, training / held-out rows: standing 0.0% / " in shown and "turning in place" in shown
    assert "warning: the held-out rows spend" in r.stdout


@pytest.mark.parametrize("entry", [None, "standing", {"regimes": "x", "warnings": [3]},
                                   {"regimes": [{"regime": "standing", "train_share": "a lot", "val_share": 0.2}],
                                    "warnings": "not a list"}])
def test_show_passes_over_a_coverage_entry_of_another_shape(entry: object, parked_fit: dict, tmp_path: Path) -> None:
    """A model file is data: a coverage entry that is missing (an older fit) or malformed is not shown."""
    doc = {**parked_fit, "coverage": entry}
    (tmp_path / "m.json").write_text(json.dumps(doc))
    r = cli("show", "m.json", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "regimes," not in r.stdout and "warning" not in r.stdout


def test_the_estimator_warns_as_python_does() -> None:
    from powerfit import PowerRegressor

    with pytest.warns(UserWarning, match="the held-out rows spend .* standing"):
        PowerRegressor(time_limit_s=2, baselines=False).fit(Table(_parked_in_validation(), {}))
