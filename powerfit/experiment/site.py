"""``powerfit experiment site``: does a robot that learns its site's terrain from its own power
plan, mission after mission, as well as one that knows it?

One mixed-terrain yard (:mod:`powerfit.sim.yards`) and a patrol of missions between four points
on its lanes (A→B, B→C, C→D, D→A, then round again: the fifth mission drives the first's leg with
what four missions learnt). The robot's prior terrain map is the yard's own with a stated
share of its regions wrong (:func:`wrong_prior`: half of them given another class of the yard's,
half left out, so that the ground beneath shows through). Four arms drive every mission on the
simulator, the Husky with its terrain model, no power term:

* ``shortest`` — the shortest path (the saving's baseline: a navigator that knows nothing of energy);
* ``full`` — the lattice's least-energy route on the true terrain (full knowledge);
* ``prior`` — the same on the prior alone;
* ``learn`` — the same on the prior fused with every earlier mission's learnt terrain
  (:mod:`powerfit.learn.fuse`), learning as it drives and replanning where the learnt ground
  changes the route's energy.

Every run is judged by the simulator's truth: its true battery energy, and for the driven cells
of the learning arm the true ground under the robot's true pose.
"""

from __future__ import annotations

import tempfile
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from powerfit.core.errors import ConfigError, PowerfitError

__all__ = ["ARMS", "PATROL", "SiteSpec", "mission_points", "run_learning", "run_mission", "wrong_prior"]

PLATFORM = "husky_a200"
ARMS = ("shortest", "full", "prior", "learn")
#: the patrol's points: a round of missions is this many legs
PATROL = 4


@dataclass(frozen=True, slots=True)
class SiteSpec:
    yard: int                        # the yard's seed
    missions: int
    wrong: float                     # the share of the prior's regions that are wrong
    seed: int                        # which regions are wrong, and how
    time_limit_s: float


def wrong_prior(world: dict[str, Any], share: float, seed: int) -> tuple[dict[str, Any], list[str]]:
    """The yard's world with ``share`` of its terrain regions wrong (see the module docstring),
    and a line per wrong region saying what was changed."""
    if not 0.0 <= share <= 1.0:
        raise ConfigError(f"--wrong {share:g}: a share of the prior's regions, 0 to 1")
    terrain = world["terrain"]
    regions = [dict(r) for r in terrain["regions"]]
    classes = sorted({terrain["default"], *(r["class"] for r in regions)})
    rng = np.random.default_rng([seed, 3301])
    n = round(share * len(regions))
    picked = sorted(rng.choice(len(regions), size=n, replace=False).tolist()) if n else []
    changes, drop = [], set()
    for j, i in enumerate(picked):
        r = regions[i]
        corner = tuple(round(float(v), 1) for v in np.min(np.asarray(r["polygon"], float), axis=0))
        if j % 2 == 0:
            others = [c for c in classes if c != r["class"]]
            new = others[int(rng.integers(len(others)))]
            changes.append(f"region {i} ({r['class']} from {corner}) drawn as {new}")
            r["class"] = new
        else:
            changes.append(f"region {i} ({r['class']} from {corner}) left out")
            drop.add(i)
    out = dict(world)
    out["terrain"] = {"default": terrain["default"], "regions": [r for i, r in enumerate(regions) if i not in drop]}
    out["name"] = f"{world.get('name', 'yard')}_prior"
    return out, changes


def mission_points(world: dict[str, Any], count: int = PATROL, *, seed: int = 0) -> list[tuple[float, float, float]]:
    """``count`` patrol points on the yard's lanes, the world's start and goal first, the others
    drawn on the lanes clear of crates, at least 15 m from the rest, the straight way from the
    point before and to the first mostly over the field (x, y, heading toward the next)."""
    from powerfit.sim.yards import YARD_CLEARANCE_M

    start, goal = world["start"], world["goals"][0]
    points = [(float(start[0]), float(start[1])), (float(goal[0]), float(goal[1]))]
    lanes = [np.asarray(r["polygon"], float) for r in world["terrain"]["regions"] if r["class"] == "asphalt"]
    crates = [(o["center"], o["size"][0]) for o in world["obstacles"] if o.get("label") == "crate"]
    fence = np.asarray(world["obstacles"][0]["points"], float)
    w, h = float(fence[:, 0].max()), float(fence[:, 1].max())
    rng = np.random.default_rng([seed, 9127])
    for _ in range(2000):
        if len(points) >= count:
            break
        x, y = float(rng.uniform(1.0, w - 1.0)), float(rng.uniform(1.0, h - 1.0))
        on_lane = any(p[:, 0].min() + 0.6 <= x <= p[:, 0].max() - 0.6 and p[:, 1].min() + 0.6 <= y <= p[:, 1].max() - 0.6
                      for p in lanes)
        clear = all(np.hypot(x - c[0], y - c[1]) > s / np.sqrt(2) + YARD_CLEARANCE_M for c, s in crates)
        inside = YARD_CLEARANCE_M <= x <= w - YARD_CLEARANCE_M and YARD_CLEARANCE_M <= y <= h - YARD_CLEARANCE_M
        if on_lane and clear and inside and all(np.hypot(x - a, y - b) >= 15.0 for a, b in points) \
                and _over_field(lanes, points[-1], (x, y)) and _over_field(lanes, (x, y), points[0]):
            points.append((x, y))
    if len(points) < count:
        raise ConfigError(f"yard {world.get('name')}: found {len(points)} of {count} patrol points on its lanes")
    out = []
    for i, (x, y) in enumerate(points):
        nx, ny = points[(i + 1) % len(points)]
        out.append((x, y, float(np.arctan2(ny - y, nx - x))))
    return out


def _over_field(lanes: list[np.ndarray], a: tuple[float, float], b: tuple[float, float]) -> bool:
    """Whether the straight way from ``a`` to ``b`` runs mostly off the lanes (the question a
    mission asks: across the field, or round by the road)."""
    t = np.linspace(0.0, 1.0, 101)[:, None]
    xy = np.asarray(a) + t * (np.asarray(b) - np.asarray(a))
    on = np.zeros(len(xy), bool)
    for p in lanes:
        on |= (xy[:, 0] >= p[:, 0].min()) & (xy[:, 0] <= p[:, 0].max()) & (xy[:, 1] >= p[:, 1].min()) \
            & (xy[:, 1] <= p[:, 1].max())
    return bool(on.mean() <= 0.5)


def missions(world: dict[str, Any], n: int) -> list[tuple[tuple[float, float, float], tuple[float, float]]]:
    """The patrol's ``n`` missions: (start pose, goal) round the patrol points."""
    pts = mission_points(world)
    return [(pts[k % len(pts)], pts[(k + 1) % len(pts)][:2]) for k in range(n)]


def _navigate(world_path: Path, start: tuple[float, float, float], goal: tuple[float, float], *, arm: str,
              terrain: Path | None, learn: bool, time_limit_s: float, seed: int) -> Any:
    from dataclasses import replace

    from powerfit.core.choices import Objective
    from powerfit.core.robot import load_platform
    from powerfit.experiment.energy import nav_params
    from powerfit.mission import NavRequest, navigate
    from powerfit.model.modelfile import bundled_model

    robot = load_platform(PLATFORM)
    params = nav_params(robot)
    params = replace(params, navigation=replace(params.navigation, learn_terrain=learn))
    req = NavRequest(world=str(world_path), start=start, goal=goal, platform=robot,
                     model=str(bundled_model(robot.name, terrain=True)), power_term=False, params=params,
                     objective=Objective.shortest if arm == "shortest" else Objective.energy, terrain=terrain,
                     time_limit_s=time_limit_s, seed=seed)
    return navigate(req)


def _row(spec: SiteSpec, arm: str, k: int, out: Any) -> dict[str, Any]:
    s = out.summary
    row: dict[str, Any] = {"arm": arm, "mission": k + 1, **{f: getattr(spec, f) for f in ("yard", "wrong", "seed")}}
    row.update({f: s.get(f) for f in ("success", "status", "collisions", "time_s", "energy_j", "path_length_m",
                                      "true_goal_error_m", "recoveries", "reference_path_m", "plan_s")})
    learning = s.get("terrain_learning") or {}
    row["terrain_replans"] = len(learning.get("replans", []))
    row["filter_ms_median"] = learning.get("filter_ms_median")
    row["filter_ms_p99"] = learning.get("filter_ms_p99")
    row["filter_ms_max"] = learning.get("filter_ms_max")
    row["_xy"] = out.plot_args["true_xy"]
    return row


def run_mission(spec: SiteSpec, arm: str, k: int) -> dict[str, Any]:
    """Mission ``k`` of an arm that learns nothing (shortest, full, prior): its row. The yard and
    its prior are written afresh from the spec where the worker runs (a remote worker has no view
    of the report folder)."""
    from powerfit.sim.yards import yard

    start, goal = missions(yard(spec.yard), spec.missions)[k]
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        prepare_folder(spec, root)
        try:
            out = _navigate(root / "world.yaml", start, goal, arm=arm,
                            terrain=root / "prior.yaml" if arm == "prior" else None, learn=False,
                            time_limit_s=spec.time_limit_s, seed=k)
        except PowerfitError as err:
            return {"arm": arm, "mission": k + 1, "success": False, "status": f"error: {str(err)[:160]}",
                    "energy_j": float("nan")}
    return _row(spec, arm, k, out)


def run_learning(spec: SiteSpec) -> dict[str, Any]:
    """Every mission of the learning arm in turn, each on the prior fused with the runs before it:
    their rows, each mission's accuracy on the cells it drove, and the belief after the last."""
    from powerfit.learn.drive import load_terrain_map
    from powerfit.learn.fuse import fuse_runs, read_run_evidence, write_site
    from powerfit.runfolder import write_run
    from powerfit.sim.yards import yard, yard_world

    truth = yard_world(spec.yard).terrain
    assert truth is not None
    rows: list[dict[str, Any]] = []
    runs: list[Path] = []
    last_belief = None
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        prepare_folder(spec, root)
        prior_path = root / "prior.yaml"
        site = prior_path
        for k, (start, goal) in enumerate(missions(yard(spec.yard), spec.missions)):
            if runs:
                evidence = [read_run_evidence(r) for r in runs]
                belief = fuse_runs(load_terrain_map(prior_path), evidence, trust=_trust())
                site = write_site(belief, str(prior_path), evidence, root / f"site_{k}.yaml", trust=_trust(),
                                  force=True)
            try:
                out = _navigate(root / "world.yaml", start, goal, arm="learn", terrain=site, learn=True,
                                time_limit_s=spec.time_limit_s, seed=k)
            except PowerfitError as err:
                rows.append({"arm": "learn", "mission": k + 1, "success": False, "status": f"error: {str(err)[:160]}",
                             "energy_j": float("nan")})
                continue
            run = root / f"run_{k}"
            write_run(out, run)
            runs.append(run)
            row = _row(spec, "learn", k, out)
            last_belief = fuse_runs(load_terrain_map(prior_path), [read_run_evidence(r) for r in runs],
                                    trust=_trust())
            row.update(driven_accuracy(last_belief, out.result.log, truth))
            rows.append(row)
    return {"rows": rows, "_belief": last_belief}


def _trust() -> float:
    from powerfit.nav.settings import NavSettings

    return NavSettings().terrain_trust


def driven_accuracy(belief: Any, log: Any, truth: Any) -> dict[str, Any]:
    """The learnt class against the true ground of the cells one run drove: per cell, the class
    under most of the rows whose (estimated) pose lies in it, at their true poses."""
    est = log[["x", "y"]].to_numpy(float)
    true_names = np.asarray(truth.names_at(log[["true_x", "true_y"]].to_numpy(float)))
    moving = (np.abs(log["odom_v_mps"].to_numpy(float)) > 0.1) | (np.abs(log["odom_omega_radps"].to_numpy(float)) > 0.1)
    k, _ = belief.best()
    learnt = np.asarray(belief.classes, dtype=object)
    votes: dict[tuple[int, int], dict[str, int]] = {}
    for p, name, m in zip(est, true_names, moving, strict=True):
        cell = belief.cell_of(p)
        if cell is None or not m:
            continue
        votes.setdefault(cell, {})[str(name)] = votes.setdefault(cell, {}).get(str(name), 0) + 1
    per: dict[str, list[int]] = {}
    for cell, v in votes.items():
        true = max(v, key=lambda c: v[c])
        per.setdefault(true, []).append(int(learnt[k[cell]] == true))
    right = sum(sum(v) for v in per.values())
    n = sum(len(v) for v in per.values())
    return {"cells_driven": n, "cells_right": right, "accuracy": right / n if n else float("nan"),
            "accuracy_by_class": {c: round(float(np.mean(v)), 3) for c, v in sorted(per.items())}}


def prepare_folder(spec: SiteSpec, folder: Path) -> list[str]:
    """Write the yard (``world.yaml``) and its wrong prior (``prior.yaml``) in ``folder``; the
    prior's changes."""
    import yaml

    from powerfit.sim.yards import yard

    world = yard(spec.yard)
    prior, changes = wrong_prior(world, spec.wrong, spec.seed)
    (folder / "world.yaml").write_text(yaml.safe_dump(world), encoding="utf-8")
    (folder / "prior.yaml").write_text(yaml.safe_dump(prior), encoding="utf-8")
    return changes


def spec_dict(spec: SiteSpec) -> dict[str, Any]:
    return asdict(spec)
