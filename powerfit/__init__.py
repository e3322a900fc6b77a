"""powerfit: data-driven power models and energy-aware NMPC for battery-powered wheeled robots.

The pipeline flows one way; no stage imports a stage to its right::

    teleop logs ──ingest──▶ table ──fit──▶ power model ──export──▶ CasADi function ──nav──▶ robot
    (.bag .db3 .mcap .csv)  (Parquet)      (JSON)                  (Function / C)          (sim | ROS)

Stages live in subpackages — :mod:`powerfit.ingest`, :mod:`powerfit.fit`,
:mod:`powerfit.export`, :mod:`powerfit.nav`, the simulator :mod:`powerfit.sim`, the ROS robots
:mod:`powerfit.ros` and :mod:`powerfit.experiment` — over one shared core
(:mod:`powerfit.core`: the robot description, errors, columns, maps, the table, the ``Robot``
seam) and the model file (:mod:`powerfit.model`). The names below are the entry points a
script imports, one per stage — :func:`simulate_teleop`, :func:`ingest_logs`,
:class:`PowerRegressor` (fit, export), :func:`plan`, :func:`navigate` — each taking the robot
description and returning a typed result; they load their stage on first use, so
``import powerfit`` stays light. (The ingest stage's entry point is ``ingest_logs`` because
``powerfit.ingest`` is its subpackage.)
"""

from __future__ import annotations

import importlib
from typing import Any

from powerfit._version import __version__

#: Public name -> the module that defines it.
_ENTRY_POINTS = {
    "load_platform": "powerfit.core.robot",
    "RobotDescription": "powerfit.core.robot",
    "PowerfitError": "powerfit.core.errors",
    "simulate_teleop": "powerfit.sim",
    "SimRun": "powerfit.sim",
    "write_log": "powerfit.sim",
    "IngestSettings": "powerfit.ingest",
    "ingest_logs": "powerfit.ingest",
    "Table": "powerfit.core.table",
    "read_table": "powerfit.core.table",
    "plot_table": "powerfit.ingest.plot",
    "fit_model": "powerfit.fit",
    "FitSettings": "powerfit.fit",
    "PowerRegressor": "powerfit.estimator",
    "load_model": "powerfit.estimator",
    "save_model": "powerfit.model.modelfile",
    "export_model": "powerfit.export",
    "load_power_function": "powerfit.export",
    "plan": "powerfit.routes",
    "PlanResult": "powerfit.nav.planning",
    "NavParams": "powerfit.nav.params",
    "load_params": "powerfit.nav.params",
    "navigate": "powerfit.mission",
    "NavOutcome": "powerfit.mission",
    "NavRequest": "powerfit.mission",
    "write_run": "powerfit.runfolder",
}

__all__ = ["__version__", *_ENTRY_POINTS]


def __getattr__(name: str) -> Any:
    if name in _ENTRY_POINTS:
        value = getattr(importlib.import_module(_ENTRY_POINTS[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'powerfit' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(__all__)
