"""The PySR engine behind the same interface — runs only where PySR and Julia are installed."""

from __future__ import annotations

import importlib.util
import shutil

import pytest

from tests.fit.test_fit import planted

pytestmark = pytest.mark.skipif(importlib.util.find_spec("pysr") is None or shutil.which("julia") is None,
                                reason="PySR needs Julia and its package registry, which this machine cannot reach")


def test_pysr_fits_a_planted_formula() -> None:
    from powerfit.core import columns as C
    from powerfit.core.table import Table
    from powerfit.fit import FitSettings, fit_model

    frame, _ = planted(n=600)
    doc = fit_model(Table(frame, {}), FitSettings(features=(C.V, C.OMEGA), engine="pysr", time_limit_s=60, baselines=False))
    assert doc["engine"]["name"] == "pysr" and doc["front"][doc["selected"]]["val"]["r2"] > 0.95
