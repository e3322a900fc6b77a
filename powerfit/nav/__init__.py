"""Navigation: RRT* reference paths and the thesis's energy-aware NMPC.

``plan_path`` (OMPL, exact grid motion checks) and ``NMPC`` (CasADi) are in place; the
closed-loop ``powerfit nav`` runner (local goal selection, lidar-triggered potential field,
replanning baseline, run logs and plots) is the next step (issue 6).
"""

from __future__ import annotations

from powerfit.nav.nmpc import NMPC, THESIS, NMPCSettings, Solution
from powerfit.nav.planning import Planner, PlanResult, inflate, plan_path, resample_path, segment_free

__all__ = ["NMPC", "NMPCSettings", "PlanResult", "Planner", "Solution", "THESIS", "inflate", "plan_path",
           "resample_path", "segment_free"]
