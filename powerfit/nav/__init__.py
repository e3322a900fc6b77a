"""Navigation: RRT* reference paths and the thesis's energy-aware NMPC.

``plan_path`` (OMPL, exact grid motion checks, :mod:`.planning`), ``NMPC`` (CasADi,
:mod:`.nmpc`), the closed loop behind ``powerfit nav`` (local goal, lidar-triggered potential
field, replanning baseline, stall recovery, run log: :mod:`.run`), the collision monitor that
checks every command (:mod:`.monitor`), occupancy-grid mapping (:mod:`.mapping`) and the
``Robot`` seam (:mod:`.robot`).
"""

from __future__ import annotations

from powerfit.nav.nmpc import NMPC, THESIS, NMPCSettings, Solution
from powerfit.nav.planning import Planner, PlanResult, inflate, plan_path, resample_path, segment_free

__all__ = [
           "NMPC",
           "THESIS",
           "NMPCSettings",
           "PlanResult",
           "Planner",
           "Solution",
           "inflate",
           "plan_path",
           "resample_path",
           "segment_free",
]
