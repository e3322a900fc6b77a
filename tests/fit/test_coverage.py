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
    f = pd.DataFrame({C.MOVING: [0.1, 0.9, 0.9, 1.0, 0.4, 0.5, 0.5, np.nan, 1.0],
                      C.TURNING: [0.9, 0.2, 0.8, 1.0, 0.0, 0.49, 0.5, 1.0, 1.0],
                      C.V: [0.0, 0.3, 0.3, 0.005, 0.0, 0.3, 0.02, 0.0, np.nan]})
    labels = regimes(f)
    assert labels is not None
    assert [REGIMES[k] if k >= 0 else None for k in labels] == [
        "standing", "driving straight", "turning while driving", "turning in place", "standing",
        "driving straight", "turning while driving", None, None]       # (the cuts: 0.5, 0.5, 0.02 m/s; NaN: no label)
    assert regimes(f.drop(columns=[C.MOVING])) is None                 # a drone's table: no report
    assert regimes(f.drop(columns=[C.V])) is None                      # no speed: in place is not told apart
    assert regimes(f.assign(**{C.MOVING: "on"})) is None               # not numbers: no report, no crash


def test_a_regime_short_in_training_is_named_and_one_in_proportion_is_not() -> None:
    labels = np.array([0] * 2 + [1] * 98 + [0] * 20 + [1] * 80 + [-1] * 50)   # (unlabelled rows are not counted)
    train = np.r_[np.arange(200) < 100, np.arange(50) < 25]
    cov = coverage(labels, train)
    assert cov[0] == {"regime": "standing", "train_rows": 2, "train_share": 0.02, "val_rows": 20, "val_share": 0.2}
    (w,) = coverage_warnings(cov)
    assert "20.0% of their rows standing (20 rows)" in w and "2.0% (2 rows)" in w and "ingest --seed" in w

    def warned(train_share: float, val_share: float) -> bool:
        return bool(coverage_warnings([{"regime": "standing", "train_rows": 1, "val_rows": 1,
                                        "train_share": train_share, "val_share": val_share}]))

    assert warned(0.049, 0.2) and not warned(0.05, 0.2)              # under a quarter of the held-out share
    assert warned(0.0, 0.05) and not warned(0.0, 0.049)              # held-out share from 5 %


def _parked_in_validation(n: int = 1200, seed: int = 0) -> pd.DataFrame:
    """Training rows that all drive; held-out rows that stand still for a quarter of the time;
    every 50th row without a speed (dropped by the fit)."""
    rng = np.random.default_rng(seed)
    val = np.arange(n) % 10 >= 7
    standing = val & (rng.random(n) < 0.25)
    v = np.where(standing, 0.0, rng.uniform(0.05, 0.22, n))
    w = np.where(standing, 0.0, rng.uniform(-1, 1, n))
    return pd.DataFrame({C.V: np.where(np.arange(n) % 50 == 0, np.nan, v), C.OMEGA: w,
                         C.MOVING: np.where(standing, 0.0, 1.0), C.TURNING: np.tanh((w / C.ONSET_RATE_RADPS) ** 2),
                         C.POWER: np.where(standing, 4.0, 6.0 + 20.0 * v**2 + 0.8 * w**2),
                         C.SPLIT: np.where(val, "val", "train")})


@pytest.fixture(scope="module")
def parked_fit() -> dict:
    return fit_model(Table(_parked_in_validation(), {}), FitSettings(features=(C.V, C.OMEGA), time_limit_s=3,
                                                                     baselines=False, mirror=True))


def test_the_fit_reports_the_regimes_and_warns_of_one_only_the_held_out_rows_show(parked_fit: dict) -> None:
    """Counted on the rows the fit used (not those it dropped, nor the mirrored copies)."""
    frame, doc = _parked_in_validation(), parked_fit
    used = frame[frame[C.V].notna()]
    assert doc["data"]["dropped_rows"] == len(frame) - len(used) > 0 and doc["data"]["mirrored_rows"] > 0
    cov = {r["regime"]: r for r in doc["coverage"]["regimes"]}
    val = used[C.SPLIT] == "val"
    assert cov["standing"]["train_rows"] == 0
    assert cov["standing"]["val_rows"] == int((val & (used[C.MOVING] == 0)).sum()) > 0.15 * val.sum()
    assert cov["turning in place"]["train_rows"] == cov["turning in place"]["val_rows"] == 0    # v >= 0.05 m/s
    assert sum(r["train_rows"] + r["val_rows"] for r in cov.values()) == len(used)
    (w,) = doc["coverage"]["warnings"]
    assert "standing" in w
    plain = frame.drop(columns=[C.MOVING, C.TURNING])
    doc = fit_model(Table(plain, {}), FitSettings(features=(C.V, C.OMEGA), time_limit_s=2, baselines=False))
    assert doc["coverage"] == {"regimes": [], "warnings": []}


def test_powerfit_fit_prints_the_warning_and_still_writes_the_model(tmp_path: Path) -> None:
    _parked_in_validation().to_csv(tmp_path / "t.csv", index=False)
    r = cli("fit", "t.csv", "-o", "m.json", "--features", "v_mps,omega_radps", "--budget", "3", "--no-baselines",
            cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "warning: the held-out rows spend" in r.stderr
    assert "a training run that spends time standing" in " ".join(r.stderr.split())    # wrapped, not cut
    assert json.loads((tmp_path / "m.json").read_text())["coverage"]["warnings"]
    r = cli("show", "m.json", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    shown = " ".join(r.stdout.split())
    assert "regimes, training / held-out rows: standing 0.0% / 2" in shown and "turning in place 0.0% / 0.0%" in shown
    assert "warning: the held-out rows spend" in r.stdout


def test_show_of_a_model_from_before_the_coverage_report(parked_fit: dict, tmp_path: Path) -> None:
    (tmp_path / "m.json").write_text(json.dumps({k: v for k, v in parked_fit.items() if k != "coverage"}))
    r = cli("show", "m.json", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "regimes," not in r.stdout and "warning" not in r.stdout


@pytest.mark.parametrize(("entry", "needle"), [
    (None, "coverage must be an object"),
    ({"regimes": "x"}, "coverage.regimes must be a list"),
    ({"regimes": [{"regime": "\x1b]0;title\x07", "train_rows": 1, "val_rows": 1, "train_share": 0.1,
                   "val_share": 0.1}]}, "coverage.regimes[0].regime must be one of standing"),
    ({"regimes": [{"regime": "standing", "train_rows": True, "val_rows": 1, "train_share": 0.1, "val_share": 0.1}]},
     "coverage.regimes[0].train_rows must be a whole number"),
    ({"regimes": [{"regime": "standing", "train_rows": 1, "val_rows": 1, "train_share": 10**400, "val_share": 0.1}]},
     "coverage.regimes[0].train_share must be a finite number"),
    ({"regimes": [{"regime": "standing", "train_rows": 1, "val_rows": 1, "train_share": 1.5, "val_share": 0.1}]},
     "coverage.regimes[0].train_share must be a share"),
    ({"regimes": [{"regime": "standing", "train_rows": 1, "val_rows": 1, "train_share": float("nan"),
                   "val_share": 0.1}]}, "coverage.regimes[0].train_share must be a finite number"),
])
def test_a_malformed_coverage_entry_is_refused_in_one_line(entry: object, needle: str, parked_fit: dict,
                                                            tmp_path: Path) -> None:
    """A model file is data: a coverage entry of another shape is refused when the file is read."""
    (tmp_path / "m.json").write_text(json.dumps({**parked_fit, "coverage": entry}))
    r = cli("show", "m.json", cwd=tmp_path)
    assert r.returncode == 1 and len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr, r.stderr
    assert needle in r.stderr and "m.json" in r.stderr, r.stderr
    assert "\x1b" not in r.stdout + r.stderr


def test_the_estimator_warns_as_python_does() -> None:
    from powerfit import PowerRegressor

    with pytest.warns(UserWarning, match="the held-out rows spend .* standing"):
        PowerRegressor(time_limit_s=2, baselines=False).fit(Table(_parked_in_validation().dropna(), {}))
