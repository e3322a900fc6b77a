"""Terrain told from the robot's own power, online, and the route replanned on what it learnt.

Each control period the battery's measured power (the robot's sensor: voltage × current; in the
simulator never its truth) is set against what the power model predicts on each terrain class
for the motion the odometry measures, where the robot stands as the current is read (the model
was fitted on the odometry's twist: it knows the power of what the wheels did). :class:`PowerLikelihood` turns the
residuals into log likelihoods — a Student-t (ν = 4) per class whose scale is that terrain's
validation residual in the model file with the battery sensor's noise and a tenth of the
prediction added (heavy tails: a
transient as the robot speeds up misfits every class, and must not condemn one), a flat density
over the motion's plausible power range for ``unknown``. The measurements of one cell are not
independent (the battery and motors lag by a few periods, and a model's error on a ground is
systematic), so each period's log likelihood counts for ``dt / 0.2 s`` of one: a faster loop gathers
no more evidence per metre than a Husky's. Standing still tells nothing (a fitted
model's idle draw is its weakest figure), so only periods that move (over 0.1 m/s or 0.1 rad/s)
are evidence, and only in a motion regime the model was taught on (a fifth of its training rows
or more, by its file's coverage).

:class:`TerrainLearner` is one of the navigator's behaviours: before each solve it adds the last
period's measurement to the :class:`~powerfit.learn.belief.TerrainBelief` cell under the robot,
and once a second, where a cell has changed its most probable class, it prices the rest of the
route on the learnt map against the map it was planned on; when they differ by more than
``replan_share``, it plans again from where it stands (the energy objective, on the learnt map)
beside the loop — the robot drives on, and takes the new route as many seconds later as planning
took — and the summary says so.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from scipy.special import gammaln

from powerfit.core.errors import PlanningError
from powerfit.core.robot import RobotDescription
from powerfit.core.terrain import TerrainLayer
from powerfit.learn.belief import UNKNOWN, TerrainBelief
from powerfit.model.power import PowerFunction
from powerfit.nav.behaviours import Period, Phase
from powerfit.nav.navigator import local_goal_index
from powerfit.nav.powerterm import cruise_energy_per_m, power_inputs

if TYPE_CHECKING:
    from powerfit.nav.navigator import Navigator

__all__ = ["CORRELATION_S", "MOVING", "PowerLikelihood", "TerrainLearner", "stand_in_for"]

#: the residuals' correlation time (s): each period's evidence counts for dt / CORRELATION_S of one
#: (the battery's reading lags the motors by under a Husky's 0.2 s period)
CORRELATION_S = 0.2
#: a period is evidence when the odometry's speed or turn rate passes these (m/s, rad/s)
MOVING = (0.1, 0.1)
_NU = 4.0       # the Student-t's degrees of freedom
#: a motion is evidence only in a regime that holds this share of the model's training rows: a
#: fitted model is trusted where it was taught (the bundled terrain model saw 90 % of its rows
#: driving straight and prices arcs at speed 80 % high on sandy loam)
REGIME_SHARE = 0.2
#: a model's error grows with the power it predicts (a turn in place misses by more watts than a
#: cruise): each class's scale has this share of its prediction added
RELATIVE_SPREAD = 0.1


def _student_t(r: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """log density of a Student-t (``_NU``) at residuals ``r`` with scales ``scale``."""
    nu = _NU
    c = gammaln((nu + 1) / 2) - gammaln(nu / 2) - 0.5 * np.log(nu * np.pi)
    out: np.ndarray = c - np.log(scale) - (nu + 1) / 2 * np.log1p((r / scale) ** 2 / nu)
    return out


@dataclass
class PowerLikelihood:
    """Log likelihoods of a measured power under each terrain class (see the module docstring).

    ``classes``: the terrain names, the last :data:`~powerfit.learn.belief.UNKNOWN`."""

    power: PowerFunction
    platform: RobotDescription
    classes: tuple[str, ...]
    scale_w: np.ndarray = field(init=False)                  # each known class's residual scale (W)
    _mapped: Any = field(init=False, repr=False)

    def __post_init__(self) -> None:
        known = self.classes[:-1]
        overall = self.power.residual_w.get("", 0.0)
        s = self.platform.sensors
        sensor = self.platform.battery.nominal_v * s.current_noise_std_a   # the current sensor's noise, as power
        self.scale_w = np.array([np.hypot(self.power.residual_w.get(c, overall), max(sensor, 1.0)) for c in known])
        self._mapped = self.power.function.map(len(known))

    def believed(self, v: float, w: float) -> bool:
        """Whether the model has seen enough of this motion's regime to be believed: at least
        :data:`REGIME_SHARE` of its training rows (every regime where its file does not say)."""
        shares = self.power.regime_share
        if not shares:
            return True
        from powerfit.fit.coverage import REGIMES, regime_of

        wl, wr = self.platform.geometry.wheel_speeds(v, w)
        moving, turning = self.platform.geometry.onset(wl, wr, w)
        k = int(regime_of(moving, turning, v))
        return k >= 0 and shares.get(REGIMES[k], 0.0) >= REGIME_SHARE

    def predict(self, v: float, w: float, a: float, alpha: float, soc: float, volt: float) -> np.ndarray:
        """The model's power (W) on each known class for one motion."""
        k = len(self.classes) - 1
        ground = {c: np.eye(k)[i] for i, c in enumerate(self.classes[:-1])}
        args = power_inputs(self.power.function, v, w, a, alpha, soc, volt, self.platform.geometry, ground)
        row = [np.full(k, float(x)) if np.ndim(x) == 0 else np.asarray(x, float) for x in args]
        return np.asarray(self._mapped(*row), float).ravel()

    def __call__(self, measured_w: float, predicted_w: np.ndarray) -> np.ndarray:
        """log p(measured | class) per class, ``unknown`` last."""
        scale = np.hypot(self.scale_w, RELATIVE_SPREAD * np.abs(predicted_w))
        known = _student_t(measured_w - predicted_w, scale)
        # unknown: flat over [0, high], high well above what any class predicts for this motion
        high = max(3.0 * float(np.max(predicted_w)), float(np.max(predicted_w + 10.0 * scale)), 10.0)
        return np.append(known, -np.log(high))


def stand_in_for(energy_per_m: Any, pf: PowerFunction, platform: RobotDescription) -> str | None:
    """The known terrain whose cruise energy per metre under ``pf`` is nearest ``energy_per_m``
    (the dearest known where that is not a number: ground never measured is avoided); None for a
    model that does not price the ground."""
    from powerfit.core.numbers import finite_number

    if not pf.terrains:
        return None
    per_m = {c: cruise_energy_per_m(pf.function, platform.geometry, v_max_mps=platform.limits.v_max_mps,
                                    voltage_v=platform.battery.nominal_v, terrain=c) for c in pf.terrains}
    if not finite_number(energy_per_m):
        return max(per_m, key=lambda c: per_m[c])
    return min(per_m, key=lambda c: abs(per_m[c] - float(energy_per_m)))


@dataclass
class _Replan:
    t_s: float
    xy: tuple[float, float]
    energy_change_pct: float
    plan_s: float
    taken_s: float | None = None       # when the robot took the new route (None: the run ended first)

    def as_dict(self) -> dict[str, Any]:
        return {"t_s": round(self.t_s, 2), "at": [round(v, 2) for v in self.xy],
                "energy_change_pct": round(self.energy_change_pct, 1), "plan_s": round(self.plan_s, 3),
                "taken_s": round(self.taken_s, 2) if self.taken_s is not None else None}


class TerrainLearner:
    """The navigator's behaviour that learns the terrain from power and replans on it.

    Args:
        belief: the belief it adds to (its prior: the map the route was planned on).
        likelihood: the measurement model.
        planned_on: the terrain layer the reference path was planned on.
        plan: (pose (x, y, θ), layer) -> a new reference path on that layer; None: learn only.
        price: (path, layer) -> the model's energy (J) of driving ``path`` on ``layer``.
        replan_share: the relative change of the remaining route's energy that replans.
        check_s: how often (robot time) the route is priced again.
    """

    phase = Phase.before_solve

    def __init__(self, belief: TerrainBelief, likelihood: PowerLikelihood, planned_on: TerrainLayer, *,
                 plan: Callable[[np.ndarray, TerrainLayer], np.ndarray] | None = None,
                 price: Callable[[np.ndarray, TerrainLayer], float] | None = None,
                 replan_share: float = 0.1, check_s: float = 1.0) -> None:
        self.belief, self.likelihood, self.planned_on = belief, likelihood, planned_on
        self.plan, self.price, self.replan_share, self.check_s = plan, price, replan_share, check_s
        self.ms: list[float] = []
        self.replans: list[_Replan] = []
        self._last: tuple[float, np.ndarray, float, float] | None = None     # (t, pose, v, omega) last period
        self._checked_t = 0.0
        self._best = belief.best()[0]
        self.stand_in: dict[str, str] = {}
        self._pending: tuple[np.ndarray, float, TerrainLayer] | None = None    # (route, ready at, its layer)

    def act(self, nav: Navigator, period: Period) -> bool:
        ob = period.ob
        t0 = time.perf_counter()
        last = self._last
        self._last = (ob.t_s, period.pose.copy(), ob.v_mps, ob.omega_radps)
        if last is not None:
            self._observe(last, ob.t_s, period.pose, ob.v_mps, ob.omega_radps, ob.voltage_v * ob.current_a, ob.soc,
                          ob.voltage_v, nav.settings.control_period_s)
            self.ms.append((time.perf_counter() - t0) * 1e3)
        if self._pending is not None:
            if ob.t_s >= self._pending[1]:
                self._take_pending(nav, period)
            return False
        if self.plan is None or ob.t_s - self._checked_t < self.check_s:
            return False
        self._checked_t = ob.t_s
        return self._check(nav, period)

    def _observe(self, last: tuple[float, np.ndarray, float, float], t: float, pose: np.ndarray, v: float, w: float,
                 measured_w: float, soc: float, volt: float, period_s: float) -> None:
        t_prev, pose_prev, v_prev, w_prev = last
        dt = t - t_prev
        if not (0.0 < dt <= 2.0 * period_s) or not np.isfinite(measured_w):
            return                                   # a wait (a replan) or a gap: no one motion to explain it
        if (abs(v) < MOVING[0] and abs(w) < MOVING[1]) or not self.likelihood.believed(v, w):
            return
        cell = self.belief.cell_of(pose[:2])        # the current is read where the robot stands now
        if cell is None:
            return
        lik = self.likelihood
        predicted = lik.predict(v, w, (v - v_prev) / dt, (w - w_prev) / dt, soc, volt)
        self.belief.add(cell, lik(measured_w, predicted) * min(1.0, dt / CORRELATION_S), measured_w * dt,
                        float(np.hypot(*(pose[:2] - pose_prev[:2]))))

    def planning_layer(self) -> TerrainLayer:
        """The learnt map as the planner and the NMPC price it: ``unknown`` ground as the known
        class whose cruise energy per metre is nearest its measured one (:func:`stand_in_for`)."""
        b = self.belief
        k, _ = b.best()
        unknown = (k == len(b.classes) - 1) & b.driven
        measured = float(np.nanmedian(b.energy_per_m()[unknown])) if unknown.any() else None
        lik = self.likelihood
        stand_in = stand_in_for(measured, lik.power, lik.platform)
        self.stand_in = {UNKNOWN: stand_in} if stand_in is not None else {}
        return b.layer("learnt terrain", self.stand_in)

    def _check(self, nav: Navigator, period: Period) -> bool:
        best = self.belief.best()[0]
        if np.array_equal(best, self._best):
            return False
        self._best = best
        layer = self.planning_layer()
        if hasattr(nav.ctrl, "terrain"):              # the NMPC prices its horizon on what it learnt
            nav.ctrl.terrain = layer
        st = nav.state
        rest = st.path[st.last:]
        if self.price is None or len(rest) < 2 or float(np.sum(np.hypot(*np.diff(rest, axis=0).T))) < 1.0:
            return False
        before, after = self.price(rest, self.planned_on), self.price(rest, layer)
        change = (after - before) / max(before, 1e-9)
        if abs(change) <= self.replan_share:
            return False
        assert self.plan is not None
        t_plan = time.perf_counter()
        try:
            path = self.plan(period.pose, layer)
        except PlanningError:
            return False                             # no route on the learnt map from here: keep the one it has
        plan_s = time.perf_counter() - t_plan
        # the planner runs beside the loop: the robot drives on along its route, and takes the new
        # one as many seconds later as planning took
        self._pending = (path, period.ob.t_s + plan_s, layer)
        self.replans.append(_Replan(period.ob.t_s, (float(period.xy[0]), float(period.xy[1])), 100.0 * change, plan_s))
        return False

    def _take_pending(self, nav: Navigator, period: Period) -> None:
        """Switch to the route planned beside the loop, from its point nearest the robot."""
        assert self._pending is not None
        path, _, layer = self._pending
        self._pending = None
        st = nav.state
        near = int(np.argmin(np.hypot(*(path - period.xy).T)))
        path = path[near:] if len(path) - near >= 2 else path[-2:]
        self.planned_on = layer
        nav.replanned.append(path)
        u = st.u
        st.restart(path, period.ob.t_s)
        st.u = u                                     # it is moving: the rate cost goes on from its last command
        st.last, period.goal_index = local_goal_index(path, period.xy, 0, nav.settings.lookahead_points)
        self.replans[-1].taken_s = period.ob.t_s

    def mark(self, t_s: np.ndarray) -> np.ndarray:
        """For a log's times, whether the robot took a route replanned on the learnt terrain then."""
        taken = [r.taken_s for r in self.replans if r.taken_s is not None]
        out: np.ndarray = np.isclose(np.asarray(t_s, float)[:, None], np.asarray(taken)[None, :]).any(axis=1) \
            if taken else np.zeros(len(t_s), bool)
        return out

    def summary(self) -> dict[str, Any]:
        """What was learnt, for the run's summary: cells driven, their classes, where the learnt
        class differs from the prior's, ``unknown`` ground and its energy per metre, the replans
        and the filter's time per period."""
        b = self.belief
        k, conf = b.best()
        driven = b.driven
        prior_k = np.argmax(b.prior, axis=0)
        out: dict[str, Any] = {
            "cells_driven": int(driven.sum()), "cell_m": b.resolution_m,
            "classes": {c: int(((k == i) & driven).sum()) for i, c in enumerate(b.classes) if ((k == i) & driven).any()},
            "changed_cells": int(((k != prior_k) & driven).sum()),
            "confidence_median": round(float(np.median(conf[driven])), 3) if driven.any() else None,
            "replans": [r.as_dict() for r in self.replans],
            "filter_ms_median": round(float(np.median(self.ms)), 4) if self.ms else None,
            "filter_ms_p99": round(float(np.percentile(self.ms, 99)), 4) if self.ms else None,
            "filter_ms_max": round(float(np.max(self.ms)), 4) if self.ms else None}
        unknown = (k == len(b.classes) - 1) & driven
        if unknown.any():
            out["unknown_cells"] = int(unknown.sum())
            out["unknown_energy_per_m"] = round(float(np.nanmedian(b.energy_per_m()[unknown])), 1)
            if self.stand_in:
                out["unknown_planned_as"] = self.stand_in[UNKNOWN]
        return out
