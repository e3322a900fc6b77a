"""Fitting: a planted formula is recovered, runs are reproducible, selection and files behave."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from powerfit.core import columns as C
from powerfit.core.table import Table
from powerfit.fit import FitSettings, baselines_of, fit_model, select
from powerfit.model.modelfile import load_model, model_from_dict, save_model


def planted(n: int = 2000, noise: float = 0.005, seed: int = 0) -> tuple[pd.DataFrame, callable]:
    rng = np.random.default_rng(seed)
    f = lambda v, w: 6.0 + 20.0 * v**2 + 0.8 * w**2          # noqa: E731
    v, w = rng.uniform(0, 0.22, n), rng.uniform(-1, 1, n)
    y = f(v, w) * (1 + noise * rng.standard_normal(n))
    frame = pd.DataFrame({C.V: v, C.OMEGA: w, C.SOC: rng.uniform(0.5, 1, n), C.POWER: y,
                          C.SPLIT: np.where(np.arange(n) % 10 < 7, "train", "val")})
    return frame, f


@pytest.fixture(scope="module")
def planted_fit() -> tuple[dict, callable]:
    frame, f = planted()
    # an evaluation budget, not a time budget: the same front however loaded the machine (the
    # suite runs on both cores); 200 000 evaluations take about 6 s alone
    doc = fit_model(Table(frame, {}), FitSettings(features=(C.V, C.OMEGA), time_limit_s=60, max_evaluations=200_000,
                                                  baselines=True, seed=3))
    return doc, f


@pytest.mark.slow
def test_recovers_a_planted_formula(planted_fit) -> None:
    doc, f = planted_fit
    model = model_from_dict(doc)
    rng = np.random.default_rng(1)
    v, w = rng.uniform(0, 0.22, 5000), rng.uniform(-1, 1, 5000)
    pred = model.predict({C.V: v, C.OMEGA: w})
    assert np.max(np.abs(pred - f(v, w)) / f(v, w)) < 0.01
    sel = doc["front"][doc["selected"]]
    assert sel["safety"]["safe"] and sel["val"]["r2"] > 0.98
    assert {"r2", "mse", "mae", "max_error", "mape"} <= set(sel["train"]) and sel["eval_ns_per_point"] > 0
    assert {"nmae", "mape_floor", "mape_rows"} <= set(sel["val"]) and sel["val"]["mape_rows"] == 1.0   # 6 W+: no floor
    names = [b["name"] for b in doc["baselines"]]
    assert "linear regression" in names and "gradient boosting" in names and len(names) == 5


def test_baselines_alone_score_as_in_the_fit(planted_fit) -> None:
    """baselines_of fits them on the rows and split fit_model uses: the same scores, given the seed
    (the fit's baselines, under its time share, may be fewer)."""
    doc, _ = planted_fit
    frame, _ = planted()
    alone = {b["name"]: b["val"]["r2"] for b in baselines_of(Table(frame, {}), FitSettings(features=(C.V, C.OMEGA), seed=3))}
    assert len(alone) == 5
    for b in doc["baselines"]:
        assert alone[b["name"]] == pytest.approx(b["val"]["r2"], abs=1e-9)
    assert alone["linear regression"] < 0.9 < alone["gradient boosting"]     # linear misses w², boosting does not


def test_model_file_round_trip(planted_fit, tmp_path: Path) -> None:
    doc, _ = planted_fit
    save_model(doc, tmp_path / "m.json")
    m = load_model(tmp_path / "m.json")
    assert m.inputs == [C.V, C.OMEGA] and m.selected == doc["selected"]
    x = {C.V: np.array([0.1, 0.2]), C.OMEGA: np.array([0.5, -0.5])}
    # the physical expression equals the normalised one with the scaler applied
    from powerfit.model.expr import evaluate, parse

    norm = doc["normalization"]["columns"]
    xn = {k: (v - norm[k]["min"]) / (norm[k]["max"] - norm[k]["min"]) for k, v in x.items()}
    yn = evaluate(parse(doc["expression_normalized"], m.inputs), xn)
    y = norm[C.POWER]["min"] + (norm[C.POWER]["max"] - norm[C.POWER]["min"]) * yn
    assert m.predict(x) == pytest.approx(y, rel=1e-9)


def test_complexity_limit_holds_in_the_front() -> None:
    """--max-complexity counts nodes as `show` prints them (a weighted variable is three), not
    the engine's own length, which would let 40 become 78."""
    from powerfit.model.expr import parse, size

    frame, _ = planted(n=600)
    doc = fit_model(Table(frame, {}), FitSettings(features=(C.V, C.OMEGA), time_limit_s=3, max_complexity=12,
                                                  baselines=False, seed=1))
    sizes = [m["complexity"] for m in doc["front"]]
    assert sizes and max(sizes) <= 12
    for m in doc["front"]:
        assert size(parse(m["expression_engine"], [C.V, C.OMEGA])) == m["complexity"]


def test_the_analytic_quotient_divides_without_poles() -> None:
    """A turn's power that falls with speed as 1/sqrt(1 + (2v)^2): `div` reaches for forms like
    w/(a + b v), with a pole where reversing makes a + b v zero; `aq` (a / sqrt(1 + b^2))
    divides without one, so every member is safe."""
    from powerfit.core.errors import ConfigError
    from powerfit.fit.engines import make_engine

    rng = np.random.default_rng(0)
    v, w = rng.uniform(-0.3, 1.0, 1500), rng.uniform(-1, 1, 1500)
    frame = pd.DataFrame({C.V: v, C.OMEGA: w, C.POWER: 20.0 + 40.0 * np.abs(w) / np.sqrt(1 + (2 * v) ** 2),
                          C.SPLIT: np.where(np.arange(v.size) % 10 < 7, "train", "val")})
    doc = fit_model(Table(frame, {}), FitSettings(features=(C.V, C.OMEGA), operators=("add", "mul", "abs", "aq"),
                                                  time_limit_s=4, baselines=False, seed=0))
    assert any("/ sqrt(1.0 + " in m["expression_engine"] for m in doc["front"])     # (how Operon writes aq)
    assert all(m["safety"]["safe"] for m in doc["front"])
    assert doc["front"][doc["selected"]]["val"]["r2"] > 0.99
    with pytest.raises(ConfigError, match="analytic quotient is Operon's"):
        make_engine("pysr", [C.V], ("add", "aq"), max_length=10, threads=1, seed=0)


def test_metrics_stay_meaningful_near_zero() -> None:
    from powerfit.fit.metrics import metrics

    y = np.r_[np.zeros(50), np.full(50, 100.0)]              # a drive that draws nothing at rest
    m = metrics(y, y + 1.0)
    assert m["nmae"] == pytest.approx(1.0 / 50.0) and m["mape"] == pytest.approx(1.0)   # over the 100 W rows only
    assert m["mape_floor"] == pytest.approx(5.0) and m["mape_rows"] == 0.5


def test_same_seed_same_front() -> None:
    # one thread: pyoperon's parallel local search is not bit-reproducible across runs
    frame, _ = planted(n=600)
    s = FitSettings(features=(C.V, C.OMEGA), time_limit_s=60, max_evaluations=50_000, baselines=False, seed=5, threads=1)
    a = fit_model(Table(frame, {}), s)
    b = fit_model(Table(frame, {}), s)
    # the search is exactly reproducible as printed; the float64 polish of constants starts from the
    # engine's constants, which agree to the digits printed, and lands within 1e-5 (measured 5e-6)
    assert [m["expression_engine"] for m in a["front"]] == [m["expression_engine"] for m in b["front"]]
    x = {C.V: frame[C.V].to_numpy(), C.OMEGA: frame[C.OMEGA].to_numpy()}
    ma, mb = model_from_dict(a), model_from_dict(b)
    for k in range(len(a["front"])):
        assert ma.predict(x, k) == pytest.approx(mb.predict(x, k), rel=1e-5)
    import dataclasses

    c = fit_model(Table(frame, {}), dataclasses.replace(s, seed=6))
    assert [m["expression_engine"] for m in a["front"]] != [m["expression_engine"] for m in c["front"]]


def test_interrupt_keeps_the_front() -> None:
    frame, _ = planted(n=600)
    seen = []

    def stop_after_two(report) -> None:
        seen.append(report.chunk)
        if report.chunk == 2:
            raise KeyboardInterrupt

    doc = fit_model(Table(frame, {}), FitSettings(features=(C.V, C.OMEGA), time_limit_s=30, baselines=False),
                    on_chunk=stop_after_two)
    assert seen == [1, 2] and doc["search"]["interrupted"] and doc["front"] and doc["selected"] is not None


def test_a_signal_a_library_swallowed_still_ends_the_search() -> None:
    """scikit-learn's MLP catches Ctrl-C and returns as if trained: the fit reads the stop flag
    before each baseline and after each phase, so a signal recorded after the first baseline
    skips the others and ends the search before its chunks; the one second of search a stopped
    fit gets keeps a front. Baselines not started within their share of the time limit are
    skipped too."""
    from powerfit.core.signals import StopFlag
    from powerfit.fit.baselines import fit_baselines

    class _ArrivesAfterTheFirstCheck(StopFlag):
        checks = 0

        @property
        def raised(self) -> bool:
            self.checks += 1
            return self.checks > 1

    frame, _ = planted(n=600)
    doc = fit_model(Table(frame, {}), FitSettings(features=(C.V, C.OMEGA), time_limit_s=30, baselines=True),
                    stop=_ArrivesAfterTheFirstCheck())
    assert [b["name"] for b in doc["baselines"]] == ["linear regression"] and len(doc["search"]["baselines_skipped"]) == 4
    assert doc["search"]["interrupted"] and doc["search"]["chunks"] == 0 and doc["front"] and doc["selected"] is not None
    X, y = frame[[C.V, C.OMEGA]].to_numpy(), frame[C.POWER].to_numpy()
    fitted, skipped = fit_baselines(X[:400], y[:400], X[400:], y[400:], 0, budget_s=0.0)
    assert not fitted and skipped[0] == "linear regression" and len(skipped) == 5


def test_a_signal_once_the_front_is_found_keeps_it(monkeypatch) -> None:
    """SIGINT while the finished front is scored: recorded, not raised; the document comes back
    whole and the caller sees the signal (the CLI then saves the model and exits 130)."""
    import os
    import signal

    from powerfit.core.signals import stop_on_signals
    from powerfit.fit import search

    real = search._score_front

    def scored_under_a_signal(*a, **k):
        os.kill(os.getpid(), signal.SIGINT)
        return real(*a, **k)

    monkeypatch.setattr(search, "_score_front", scored_under_a_signal)
    frame, _ = planted(n=600)
    with stop_on_signals() as stop:
        doc = fit_model(Table(frame, {}), FitSettings(features=(C.V, C.OMEGA), time_limit_s=30, max_evaluations=50_000,
                                                      baselines=False), stop=stop)
    assert stop.raised and doc["front"] and doc["selected"] is not None and not doc["search"]["interrupted"]


def _member(c: int, mse: float, safe: bool = True) -> dict:
    return {"complexity": c, "val": {"mse": mse}, "safety": {"safe": safe}}


def test_selection_rule() -> None:
    rng = np.random.default_rng(0)
    e = rng.standard_normal(2000)                       # the best model's residuals: noise
    resid = {5: e + 1.0, 9: e + 0.01 * rng.standard_normal(2000), 12: e, 20: e - 0.001 * rng.standard_normal(2000)}
    members = [_member(c, float(np.mean(r**2))) for c, r in resid.items()] + [_member(4, 0.25, safe=False)]
    sq = [r**2 for r in resid.values()] + [(0.5 * e) ** 2]
    # the simplest safe member not significantly worse than the best safe one: complexity 9
    assert members[select(members, sq)]["complexity"] == 9
    # a member clearly worse is never chosen, however simple
    rest, rest_sq = members[:1] + members[2:], sq[:1] + sq[2:]
    assert rest[select(rest, rest_sq)]["complexity"] == 12
    assert select([_member(3, 1.0, safe=False)], [e**2]) is None


def test_csv_table_without_metadata(tmp_path: Path) -> None:
    frame, _ = planted(n=400)
    frame.drop(columns=[C.SPLIT]).to_csv(tmp_path / "t.csv", index=False)
    from powerfit.core.table import read_table

    doc = fit_model(read_table(tmp_path / "t.csv"), FitSettings(features=(C.V, C.OMEGA), time_limit_s=4,
                                                                baselines=False))
    assert "computed" in doc["data"]["split"] and doc["data"]["val_rows"] > 50


def test_mirror_trains_on_the_turn_the_other_way_and_keeps_validation_measured() -> None:
    from powerfit.core.errors import FitError
    from powerfit.fit.search import _prepare

    frame, _ = planted(n=200)
    frame[C.WHEEL_L], frame[C.WHEEL_R] = frame[C.V] - 0.1 * frame[C.OMEGA], frame[C.V] + 0.1 * frame[C.OMEGA]
    feats = (C.V, C.OMEGA, C.WHEEL_L, C.WHEEL_R)
    plain = _prepare(Table(frame, {}), FitSettings(features=feats), "t")
    d = _prepare(Table(frame, {}), FitSettings(features=feats, mirror=True), "t")
    n_tr = int(plain.train.sum())
    assert len(d.y) == len(plain.y) + n_tr and int(d.train.sum()) == 2 * n_tr and d.rows == plain.rows
    assert np.array_equal(d.X[~d.train], plain.X[~plain.train])              # validation: the measured rows
    m = d.X[len(plain.y):]
    tr = plain.X[plain.train]
    np.testing.assert_array_equal(m[:, 1], -tr[:, 1])                        # the turn the other way
    np.testing.assert_array_equal(m[:, [2, 3]], tr[:, [3, 2]])               # the wheels trade places
    np.testing.assert_array_equal(m[:, 0], tr[:, 0])
    with pytest.raises(FitError, match="without wheel_right_radps"):
        _prepare(Table(frame, {}), FitSettings(features=(C.V, C.WHEEL_L), mirror=True), "t")


@pytest.mark.slow
def test_mirror_makes_a_one_sided_log_predict_the_other_turn() -> None:
    """A log that only ever turned left: with --mirror the model draws the same power turning right."""
    rng = np.random.default_rng(4)
    n = 1500
    v, w = rng.uniform(0, 0.22, n), rng.uniform(0.0, 1.0, n)
    frame = pd.DataFrame({C.V: v, C.OMEGA: w, C.POWER: 6.0 + 20.0 * v**2 + 3.0 * w,
                          C.SPLIT: np.where(np.arange(n) % 10 < 7, "train", "val")})
    doc = fit_model(Table(frame, {}), FitSettings(features=(C.V, C.OMEGA), time_limit_s=6, baselines=False, seed=2,
                                                  mirror=True))
    model = model_from_dict(doc)
    vv, ww = rng.uniform(0, 0.22, 2000), rng.uniform(-1.0, 0.0, 2000)
    truth = 6.0 + 20.0 * vv**2 + 3.0 * np.abs(ww)
    assert np.max(np.abs(model.predict({C.V: vv, C.OMEGA: ww}) - truth) / truth) < 0.03
    assert doc["settings"]["mirror"] is True


def test_the_held_out_score_is_given_per_terrain_with_the_baselines() -> None:
    """A table with terrain indicators: the selected expression and each baseline are scored on
    the held-out rows of each terrain, whether or not the indicators are inputs."""
    rng = np.random.default_rng(4)
    n = 1500
    snow = rng.random(n) < 0.4
    v = rng.uniform(0, 1, n)
    frame = pd.DataFrame({C.V: v, "terrain_asphalt": (~snow).astype(float), "terrain_snow": snow.astype(float),
                          C.POWER: 20 + np.where(snow, 200, 100) * v + rng.normal(0, 1, n),
                          C.SPLIT: np.where(np.arange(n) % 10 < 7, "train", "val")})
    doc = fit_model(Table(frame, {}), FitSettings(features=(C.V, "terrain_snow"), time_limit_s=30, chunks=5,
                                                  max_evaluations=50_000, baselines=True, seed=1))
    by = doc["validation_terrains"]
    assert set(by) == {"asphalt", "snow"}
    assert by["snow"]["rows"] == int((snow & (frame[C.SPLIT] == "val").to_numpy()).sum())
    assert all(0 < v["nmae"] < 1 for v in by.values())
    assert all(set(b["val_by"]) == {"asphalt", "snow"} for b in doc["baselines"])
