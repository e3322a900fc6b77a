"""powerfit: data-driven power models and energy-aware NMPC for differential-drive robots.

The pipeline flows one way; no stage imports a stage to its right::

    teleop logs ──ingest──▶ table ──fit──▶ power model ──export──▶ CasADi function ──nav──▶ robot
    (.bag .db3 .mcap .csv)  (Parquet)      (JSON)                  (module / C)            (sim | ROS)

Stages live in subpackages: :mod:`powerfit.sim` (the simulated TurtleBot3 and its true
physics), :mod:`powerfit.ingest`, :mod:`powerfit.fit`, :mod:`powerfit.export`,
:mod:`powerfit.nav` and :mod:`powerfit.experiment`. Shared vocabulary lives in
:mod:`powerfit.columns` (column names with units) and :mod:`powerfit.errors`.
"""

from __future__ import annotations

__version__ = "0.1.0"
__all__ = ["__version__"]
