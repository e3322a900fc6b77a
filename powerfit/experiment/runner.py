"""Dispatch the chapter-4 runs with dask.distributed and collect one row per run.

Every run is a pure function of its :class:`RunSpec` and the configuration's reference path
(planned once in the driver, the same for every run of a configuration, as the thesis did), so
a run gives the same row on any worker. ``run_experiment`` sends them to a ``LocalCluster`` of
``workers`` processes or to an existing scheduler at ``scheduler`` — the same code path.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from powerfit.core.errors import ConfigError

__all__ = ["PROFILES", "RUN_MODES", "SCHEDULER_TIMEOUT_S", "ExperimentInterrupted", "ExperimentSettings", "RunSpec",
           "check_scheduler", "on_cluster", "plan_specs", "reference_paths", "run_experiment", "run_one"]

#: The profiles the experiment compares, and its modes: the NMPC's modes and the run without a power term.
PROFILES = ("thesis", "fast")
RUN_MODES = ("no_power", "power", "energy")
REPLAN_CONFIGS = (1, 3)
#: How long a ``--scheduler`` is waited for (the connection, then dask's handshake).
SCHEDULER_TIMEOUT_S = 10.0


@dataclass(frozen=True, slots=True)
class RunSpec:
    scenario: int            # thesis configuration 1..5
    profile: str
    mode: str
    avoid: str
    seed: int


@dataclass(frozen=True, slots=True)
class ExperimentSettings:
    runs: int = 3
    configs: tuple[int, ...] = (1, 2, 3, 4, 5)
    profiles: tuple[str, ...] = PROFILES
    modes: tuple[str, ...] = RUN_MODES
    replan_configs: tuple[int, ...] = REPLAN_CONFIGS
    time_limit_s: float = 300.0
    start_jitter_m: float = 0.01


def reference_paths(configs: tuple[int, ...] = (1, 2, 3, 4, 5)) -> dict[int, np.ndarray]:
    """The reference path of each thesis configuration, as the experiment plans them: RRT* on the
    obstacles visible at the start, inflated by the robot's radius + 0.055 m, an iteration budget,
    seed 0 (the same paths in any process, in any order)."""
    from powerfit.nav.planning import reference_path
    from powerfit.sim import default_platform, known_map, thesis_world

    platform = default_platform()
    out = {}
    for c in configs:
        w = thesis_world(c)
        out[c] = reference_path(known_map(w), (w.start[0], w.start[1]), w.goals[0], platform).path
    return out


def plan_specs(s: ExperimentSettings) -> list[RunSpec]:
    specs = [RunSpec(c, p, m, "potential", seed) for c in s.configs for p in s.profiles for m in s.modes
             for seed in range(s.runs)]
    specs += [RunSpec(c, p, "no_power", "replan", seed) for c in s.replan_configs if c in s.configs
              for p in s.profiles for seed in range(s.runs)]
    return specs


_POWER_CACHE: dict[str, Any] = {}


def _power(model_path: str) -> Any:
    from powerfit.export import load_power_function
    from powerfit.nav.nmpc import CONTROLLER_SMOOTH_ABS

    if model_path not in _POWER_CACHE:
        _POWER_CACHE[model_path] = load_power_function(Path(model_path), clamp=True, smooth_abs=CONTROLLER_SMOOTH_ABS)
    return _POWER_CACHE[model_path]


def run_one(spec: RunSpec, reference: np.ndarray, model_path: str, time_limit_s: float = 300.0,
            start_jitter_m: float = 0.01, keep_log: bool = False) -> dict[str, Any]:
    """Drive one run on the simulator; the row of results.csv (and the log when ``keep_log``)."""
    from powerfit.nav.localize import ScanLocalizer
    from powerfit.nav.nmpc import NMPC
    from powerfit.nav.params import NavOverrides, resolve_params
    from powerfit.nav.run import Replanner, run_navigation
    from powerfit.sim import SimRobot, Simulator, default_platform, known_map, thesis_world

    w = thesis_world(spec.scenario)
    params = default_platform()
    rng = np.random.default_rng([spec.scenario, spec.seed, 7])
    jitter = rng.uniform(-start_jitter_m, start_jitter_m, 2)
    start = (w.start[0] + jitter[0], w.start[1] + jitter[1], w.start[2])
    power = None if spec.mode == "no_power" else _power(model_path)
    nav = resolve_params(spec.profile, NavOverrides(mode="power" if spec.mode == "no_power" else spec.mode,  # type: ignore[arg-type]
                                                    time_limit_s=time_limit_s), platform=params)
    ctrl = NMPC(nav.controller, power=power, platform=params)
    known = known_map(w)
    replanner = Replanner(known, params, seed=spec.seed)     # replans, or recovers a stall
    sim = Simulator(params, w, start=start, seed=1000 * spec.scenario + spec.seed)
    t = time.perf_counter()
    res = run_navigation(SimRobot(sim, seed=spec.seed), reference, w.goals[0], ctrl,
                         settings=nav.navigation, avoid=spec.avoid, replanner=replanner,
                         localizer=ScanLocalizer(known, start, settings=nav.localization))
    wall = time.perf_counter() - t
    s = res.summary
    log = res.log
    from powerfit.experiment.bound import driven_path_bound

    tr = sim.trace
    xy = np.column_stack([tr["x"], tr["y"]])
    driven_bound_j = driven_path_bound(xy, params, voltage_v=float(tr["voltage_v"][0]), v_max_mps=nav.controller.v_max_mps)
    pred, true = log["power_predicted_w"].to_numpy(), log["power_true_w"].to_numpy()
    ok = np.isfinite(pred) & np.isfinite(true) & (true > 0)
    row: dict[str, Any] = {**asdict(spec), "success": bool(s["success"]), "status": s["status"],
                           "collisions": int(s["collisions"]), "time_s": s["time_s"], "energy_j": s["energy_j"],
                           "compute_s": s["compute_s"], "wall_s": wall, "path_length_m": s["path_length_m"],
                           "min_clearance_m": s["min_clearance_m"], "solve_ms_median": s["solve_ms_median"],
                           "solve_ms_p95": s["solve_ms_p95"], "failed_solves": s["failed_solves"],
                           "replans": s["replans"], "replan_s": s["replan_s"], "recoveries": s["recoveries"],
                           "monitor_limited": s["monitor_limited"], "driven_bound_j": driven_bound_j,
                           "true_goal_error_m": s.get("true_goal_error_m", float("nan")),
                           "localization_error_max_m": s.get("localization_error_max_m", float("nan")),
                           "prediction_mape_pct": float(np.mean(np.abs(pred[ok] - true[ok]) / true[ok]) * 100)
                           if ok.any() else float("nan")}
    if keep_log:
        row["_log"] = log
        row["_true_xy"] = xy
        row["_replanned"] = res.replanned
    return row


def check_scheduler(address: str, timeout_s: float = SCHEDULER_TIMEOUT_S) -> None:
    """Refuse a ``--scheduler`` that nothing listens at, before any work starts. A TCP address
    (``tcp://host:port`` or ``host:port``) is tried with a plain connection, which a closed port
    refuses at once (dask's client retries until its timeout); other protocols are left to dask."""
    import socket
    from urllib.parse import urlsplit

    url = urlsplit(address if "://" in address else f"tcp://{address}")
    try:
        host, port = url.hostname, url.port
    except ValueError as err:                   # a port that is not a number
        raise ConfigError(f"--scheduler {address}: not an address ({err}); write tcp://host:port") from err
    if url.scheme != "tcp":
        return
    if not host or port is None:
        raise ConfigError(f"--scheduler {address}: no host and port; write tcp://host:port")
    try:
        socket.create_connection((host, port), timeout=timeout_s).close()
    except socket.gaierror as err:
        raise ConfigError(f"--scheduler {address}: cannot resolve the host {host!r} ({err.strerror}); "
                          "give the scheduler's name or IP address") from err
    except OSError as err:
        raise ConfigError(f"--scheduler {address}: nothing answers there ({err.strerror or type(err).__name__}); "
                          "start `dask scheduler` or leave --scheduler out") from err


class ExperimentInterrupted(KeyboardInterrupt):
    """A signal ended an experiment; its message says what was kept."""


def _write_partial(folder: Path, calls: list[tuple[Any, ...]], rows: list[dict[str, Any]], done: list[int]) -> Path:
    """The runs that finished, as a report folder that says it is partial: ``folder``, or beside
    it where a report is there already (``--force``: the complete report it would have replaced
    stays); the folder written."""
    from powerfit.core.outputs import atomic_path

    if folder.exists() or folder.is_symlink():
        folder = folder.with_name(folder.name + ".partial")
    flat = [{"call": i, **{k: v for k, v in rows[i].items()
                           if v is None or isinstance(v, str | bool | int | float | np.number)}} for i in sorted(done)]
    with atomic_path(folder, force=True) as tmp:
        tmp.mkdir()
        pd.DataFrame(flat).to_csv(tmp / "results.csv", index=False)
        (tmp / "report.md").write_text(
            f"# PARTIAL: {len(done)} of {len(calls)} runs\n\nA signal (Ctrl-C or SIGTERM) ended the experiment after {len(done)} of its "
            f"{len(calls)} runs had finished; they are in results.csv, one row each (`call`: the run's place in the "
            "experiment's order). The tables, figures and verdicts need every run: run the experiment again for "
            "them.\n", encoding="utf-8")
    return folder


def on_cluster(fn: Callable[..., dict[str, Any]], calls: list[tuple[Any, ...]], *, workers: int = 2,
               scheduler: str | None = None, progress: Callable[[int, int], None] | None = None,
               partial: Path | None = None) -> list[dict[str, Any]]:
    """``fn(*args)`` for every ``args`` of ``calls`` on a dask cluster — a ``LocalCluster`` of
    ``workers`` processes, or the scheduler at ``scheduler`` — results in the order of ``calls``.

    On Ctrl-C or SIGTERM the runs not finished are cancelled, those that finished are written to
    ``partial`` (a report folder that says it is partial) and :class:`ExperimentInterrupted` says
    so. The LocalCluster's workers never see SIGINT (a terminal's Ctrl-C reaches its whole process
    group): they are shut down by the cluster, quietly, instead of each printing a traceback."""
    from dask.distributed import Client, LocalCluster, as_completed

    cluster = None
    if scheduler is None:
        # ":0": the dashboard on a free port, so that two experiments on one machine do not collide
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=":0",
                               silence_logs=40, preload=["powerfit.experiment.quiet"])   # (workers ignore SIGINT)
        client = Client(cluster)
    else:
        try:
            client = Client(scheduler, timeout=f"{SCHEDULER_TIMEOUT_S:g}s")
        except (OSError, TimeoutError, ValueError, MemoryError) as err:   # (something else answering: garbage sizes)
            raise ConfigError(f"--scheduler {scheduler}: no dask scheduler answers there within "
                              f"{SCHEDULER_TIMEOUT_S:g} s ({type(err).__name__}); start `dask scheduler` or leave --scheduler out") from err
    rows: list[dict[str, Any]] = [{}] * len(calls)
    done: list[int] = []
    try:
        futures = [client.submit(fn, *args, pure=False) for args in calls]
        index = {f.key: i for i, f in enumerate(futures)}
        try:
            for fut in as_completed(futures):
                rows[index[fut.key]] = fut.result()
                done.append(index[fut.key])
                if progress is not None:
                    progress(len(done), len(calls))
        except KeyboardInterrupt as err:
            client.cancel(futures)
            kept = ""
            if partial is not None:
                kept = f"; they are in {_write_partial(partial, calls, rows, done)} (a partial report)"
            raise ExperimentInterrupted(f"{len(done)} of {len(calls)} runs had finished{kept}") from err
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return rows


def run_experiment(settings: ExperimentSettings, references: dict[int, np.ndarray], model_path: str, *,
                   workers: int = 2, scheduler: str | None = None, keep_logs: frozenset[RunSpec] = frozenset(),
                   progress: Callable[[int, int], None] | None = None,
                   partial: Path | None = None) -> tuple[pd.DataFrame, dict[RunSpec, dict[str, Any]]]:
    """All runs of ``settings`` on a dask cluster (:func:`on_cluster`): one row per run, in spec order,
    and for the specs in ``keep_logs`` their run log, true path and replanned paths (``_log``,
    ``_true_xy``, ``_replanned``)."""
    specs = plan_specs(settings)
    calls = [(spec, references[spec.scenario], model_path, settings.time_limit_s, settings.start_jitter_m,
              spec in keep_logs) for spec in specs]
    rows = on_cluster(run_one, calls, workers=workers, scheduler=scheduler, progress=progress, partial=partial)
    logs: dict[RunSpec, dict[str, Any]] = {}
    for spec, row in zip(specs, rows, strict=True):
        extra: dict[str, Any] = {k: row.pop(k) for k in ("_log", "_true_xy", "_replanned") if k in row}
        if extra:
            logs[spec] = extra
    return pd.DataFrame(rows), logs
