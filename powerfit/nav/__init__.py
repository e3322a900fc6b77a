"""Navigation: RRT* reference paths and the thesis's energy-aware NMPC.

``plan_path`` (OMPL, exact grid motion checks, :mod:`.planning`), ``NMPC`` (CasADi,
:mod:`.nmpc`), the closed loop behind ``powerfit nav`` (local goal, lidar-triggered potential
field, replanning baseline, stall recovery, run log: :mod:`.run`), the collision monitor that
checks every command (:mod:`.monitor`). A robot arrives as a :class:`powerfit.core.Robot` and
the power model as a CasADi ``Function``: nav imports neither the simulator nor the fit.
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
