"""``ingest(paths, settings) -> Table``: logs of one or more runs to one training table."""

from __future__ import annotations

import difflib
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field, fields, replace
from enum import Enum
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from powerfit.core import columns as C
from powerfit.core.choices import SocMethod, TimeBase
from powerfit.core.errors import ConfigError, IngestError, RoleError
from powerfit.core.numbers import brief, finite_number
from powerfit.core.outputs import distinct_inputs, sha256_of
from powerfit.core.robot import Drive, RobotDescription, default_platform
from powerfit.core.robot_ranges import RANGES
from powerfit.core.table import TABLE_SCHEMA_VERSION, Split, Table, TableMeta, assign_split, minmax_scaler
from powerfit.core.version import __version__
from powerfit.ingest import derive
from powerfit.ingest._formats import open_log
from powerfit.ingest.checks import check_power, robot_warnings
from powerfit.ingest.interfaces import LogFile, TopicInfo
from powerfit.ingest.resample import (
    Series,
    clean,
    find_segments,
    grid_for,
    resample_hold,
    resample_mean,
)
from powerfit.ingest.roles import Role, assign_roles, check_current_topic, required_roles, split_field
from powerfit.ingest.streams import CLOCK_OFFSET_S, RunStreams, read_run, split_at_clock_jumps

__all__ = ["CLOCK_OFFSET_S", "IngestSettings", "SocMethod", "TimeBase", "ingest", "ingest_logs"]


@dataclass(frozen=True, slots=True)
class IngestSettings:
    """Settings of :func:`ingest` (the CLI's options)."""

    rate_hz: float = 10.0
    time: TimeBase = TimeBase.log
    topics: dict[Role, str] = field(default_factory=dict)
    current_topic: str | None = None
    current_field: str | None = None           # a field of any message type; None: a std_msgs number's data
    current_raw: bool = False
    soc: SocMethod = SocMethod.auto
    capacity_ah: float | None = None          # None: the platform's pack
    soc_voltage_range: tuple[float, float] = derive.SOC_VOLTAGE_RANGES["thesis"]
    split: Split = Split.run
    val_frac: float = 0.3
    seed: int = 0
    max_gap_s: float = 0.5
    typestore: str | None = None
    recover: bool = False
    platform: RobotDescription | None = None   # None: the recipe's platform, else the TurtleBot3 Burger
    recipe: str | None = None                  # a bundled recipe's name or a recipe YAML: tabular logs

    @property
    def robot(self) -> RobotDescription:
        return self.platform if self.platform is not None else default_platform()

    def __post_init__(self) -> None:
        for name, enum in (("time", TimeBase), ("soc", SocMethod), ("split", Split)):
            value = getattr(self, name)
            try:
                object.__setattr__(self, name, enum(value))
            except ValueError as err:
                choices = ", ".join(m.value for m in enum)
                raise ConfigError(f"{name} = {value!r}: choose one of {choices}") from err
        if not (np.isfinite(self.rate_hz) and 0 < self.rate_hz <= 1000):
            raise ConfigError(f"--rate {self.rate_hz}: must be in (0, 1000] Hz")
        if not 0 < self.val_frac < 1:
            raise ConfigError(f"--val-frac {self.val_frac}: must be between 0 and 1")
        if not self.max_gap_s > 0:
            raise ConfigError(f"--max-gap {self.max_gap_s}: must be > 0 s")
        if self.capacity_ah is not None:         # the range a robot file's capacity_ah meets
            lo, hi = RANGES["capacity_ah"]
            if not (finite_number(self.capacity_ah) and lo <= self.capacity_ah <= hi):
                raise ConfigError(f"--capacity {brief(self.capacity_ah)}: must be {lo:g} to {hi:g} Ah")
        if Role.current in self.topics and split_field(self.topics[Role.current])[1] is not None:
            # --topic current=TOPIC.FIELD: the current from a field of any message
            if self.current_topic:
                raise ConfigError(f"--topic current={self.topics[Role.current]} and --current-topic "
                                  f"{self.current_topic} both name the current: give one")
            topics = dict(self.topics)
            topic, path = split_field(topics.pop(Role.current))
            object.__setattr__(self, "topics", topics)
            object.__setattr__(self, "current_topic", topic)
            object.__setattr__(self, "current_field", path)
        if self.current_raw and not self.current_topic:
            raise ConfigError("--current-raw needs --current-topic NAME (the topic carrying ADC counts)")
        lo, hi = self.soc_voltage_range
        if not hi > lo:
            raise ConfigError(f"SoC voltage range {lo}..{hi}: the upper voltage must exceed the lower")


@dataclass
class _Run:
    logs: list[LogFile]
    span: tuple[int, int]
    clash: str | None = None          # why this log was kept apart from an overlapping run


def _span(lf: LogFile, topics: dict[str, Any]) -> tuple[int, int] | None:
    times = [t.log_ns for t in topics.values() if len(t.log_ns)]
    if not times:
        return None
    return int(min(t.min() for t in times)), int(max(t.max() for t in times))


def _fmt_time(ns: int) -> str:
    return str(pd.Timestamp(ns, unit="ns"))


def _group_runs(logs: list[LogFile], spans: list[tuple[int, int] | None], carried: list[set[str]],
                warnings: list[str]) -> list[_Run]:
    """Logs whose time spans overlap (within 60 s) and that carry *different* topics form one run
    (per-topic CSV exports of one drive); a log that carries a topic the run already has is
    another recording, kept as its own run even where its clock overlaps."""
    items = sorted((sp, i) for i, sp in enumerate(spans) if sp is not None)
    runs: list[_Run] = []
    topics: list[set[str]] = []
    for sp, i in items:
        lf = logs[i]
        near = [k for k, r in enumerate(runs) if sp[0] <= r.span[1] + 60 * 10**9 and r.span[0] <= sp[1] + 60 * 10**9]
        join = next((k for k in near if not (topics[k] & carried[i])), None)
        if join is not None:
            runs[join].logs.append(lf)
            runs[join].span = (min(runs[join].span[0], sp[0]), max(runs[join].span[1], sp[1]))
            topics[join] |= carried[i]
            continue
        clash = None
        if near:
            k = near[0]
            clash = (f"{lf.path} carries {', '.join(sorted(topics[k] & carried[i]))} over the same time as "
                     f"{', '.join(str(x.path) for x in runs[k].logs)}")
            warnings.append(f"{clash}: kept as separate runs")
        runs.append(_Run([lf], sp, clash))
        topics.append(set(carried[i]))
    return runs


def ingest_logs(paths: Sequence[Path | str] | Path | str, *, platform: RobotDescription | str | None = None,
                progress: Callable[[str], None] | None = None, **options: Any) -> Table:
    """:func:`ingest` for scripts: one log or several, the robot description by object, bundled
    name or YAML file, and :class:`IngestSettings`' fields as keywords (``rate_hz=20``,
    ``split="run"``, ``capacity_ah=2.0``...)."""
    from powerfit.core.robot import load_platform

    unknown = sorted(set(options) - {f.name for f in fields(IngestSettings)} - {"platform"})
    if unknown:
        raise ConfigError(f"ingest_logs: no setting {unknown[0]!r}; settings: "
                          f"{', '.join(f.name for f in fields(IngestSettings))}")
    if platform is not None:
        options["platform"] = platform if isinstance(platform, RobotDescription) else load_platform(platform)
    # (None: the recipe's platform where a recipe names one, else the TurtleBot3 Burger)
    logs: list[Path | str] = [paths] if isinstance(paths, str | Path) else list(paths)
    return ingest(logs, IngestSettings(**options), progress=progress)


def ingest(paths: Sequence[Path | str], settings: IngestSettings | None = None,
           progress: Callable[[str], None] | None = None) -> Table:
    """Turn teleop logs into one resampled training table (see the package docstring)."""
    s = settings or IngestSettings()
    if not paths:
        raise ConfigError("no input logs given")
    distinct_inputs(paths, "log")
    say = progress or (lambda _msg: None)
    if s.recipe is not None:
        from powerfit.core.robot import load_platform
        from powerfit.ingest.recipe import load_recipe
        from powerfit.ingest.tabular import ingest_with_recipe

        recipe = load_recipe(s.recipe)
        robot = s.platform if s.platform is not None else load_platform(recipe.platform) if recipe.platform \
            else default_platform()
        return ingest_with_recipe(paths, recipe, robot, rate_hz=s.rate_hz, split=s.split, val_frac=s.val_frac,
                                  seed=s.seed, max_gap_s=s.max_gap_s, capacity_ah=s.capacity_ah,
                                  settings=replace(s, platform=robot), progress=say)
    logs: list[LogFile] = []
    try:
        for p in paths:
            say(f"opening {p}")
            logs.append(open_log(p, typestore=s.typestore, recover=s.recover))
        return _ingest(logs, paths, s, say)
    finally:
        for lf in logs:
            lf.close()


def _ingest(logs: list[LogFile], paths: Sequence[Path | str], s: IngestSettings,
            say: Callable[[str], None]) -> Table:
    warnings = [w for lf in logs for w in lf.warnings]
    union: dict[str, TopicInfo] = {}
    for lf in logs:
        for name, ti in lf.topics.items():
            prev = union.get(name)
            union[name] = TopicInfo(name, ti.msgtype, ti.count + (prev.count if prev else 0))
    where = ", ".join(str(p) for p in paths)
    roles = assign_roles(union, s.topics, source=where, tables=all(lf.format == "csv (generic)" for lf in logs))
    if s.current_topic and s.current_topic not in union:
        hint = difflib.get_close_matches(s.current_topic, list(union), n=1)
        more = f"; did you mean {hint[0]}?" if hint else f"; topics: {', '.join(sorted(union))}"
        raise RoleError(f"{where}: --current-topic {s.current_topic}: no such topic{more}")
    if s.current_topic and s.current_field is None:
        check_current_topic(union, s.current_topic, source=where)
    # spans from the role topics' log times, to group logs into runs
    names = list(roles.values()) + ([s.current_topic] if s.current_topic else [])
    spans, carried = [], []
    for lf in logs:
        got = lf.read([n for n in names if n in lf.topics])
        spans.append(_span(lf, got))
        carried.append({n for n, t in got.items() if len(t.log_ns)})
    runs = _group_runs(logs, spans, carried, warnings)
    if not runs:
        raise IngestError(f"{where}: the logs hold no messages on the role topics "
                          f"({', '.join(f'{r.value}={n}' for r, n in roles.items())})")
    clocks: dict[str, float] = {}
    frames, seg_meta = [], []
    seg_id = run_id = 0
    for k, run in enumerate(runs):
        say(f"resampling run {k + 1} of {len(runs)}")
        need = set(required_roles(roles))
        present = {r for r in need if any(roles[r] in lf.topics for lf in run.logs)}
        if present != need and run.clash is not None:
            raise IngestError(f"{run.clash}: two recordings (or one given twice), and this one alone lacks "
                              f"{' and '.join(sorted(r.value for r in need - present))}; "
                              "ingest each recording on its own")
        if present != need:
            others = [f"{', '.join(str(lf.path) for lf in r.logs)} spans {_fmt_time(r.span[0])} .. {_fmt_time(r.span[1])}"
                      for r in runs]
            raise IngestError(f"{where}: clock mismatch — the logs do not overlap in time, so "
                              f"{' and '.join(sorted(r.value for r in need - present))} cannot be "
                              f"aligned with the rest ({'; '.join(others)}); export all topics with the same "
                              "clock (record time) or ingest each run on its own")
        for piece in split_at_clock_jumps(read_run(run.logs, roles, s, warnings, clocks), warnings):
            frame, segs = _resample_run(piece, roles, s, warnings, clocks, run_id, seg_id)
            run_id += 1
            seg_id += len(segs)
            seg_meta.extend(segs)
            frames.append(frame)
    frame = pd.concat(frames, ignore_index=True)
    if len(frame) == 0:
        raise IngestError(f"{where}: no rows after resampling — the role topics never overlap for longer "
                          f"than one grid step at {s.rate_hz} Hz (max gap {s.max_gap_s} s)")
    labels, split_note = assign_split(frame[C.SEGMENT].to_numpy(), frame[C.T].to_numpy(), s.split,
                                      s.val_frac, s.seed)
    frame[C.SPLIT] = labels
    scaler, constant = minmax_scaler(frame, labels == "train")
    for c in constant:
        warnings.append(f"column {c} is constant on the training rows; kept, flagged, excluded from default features")
    check_power(frame, where)
    warnings += robot_warnings(frame, s.robot, where)
    meta: TableMeta = {
        "schema_version": TABLE_SCHEMA_VERSION,
        "powerfit_version": __version__,
        "sources": [{"path": str(lf.path), "sha256": sha256_of(lf.path), "format": lf.format} for lf in logs],
        "topics": {r.value: n for r, n in roles.items()} | ({Role.battery_voltage.value: s.topics[Role.battery_voltage]}
                                                            if Role.battery_voltage in s.topics else {})
        | ({"current": s.current_topic + (f".{s.current_field}" if s.current_field else "")} if s.current_topic else {}),
        "rate_hz": s.rate_hz,
        "time_base": s.time.value,
        "clock_offsets_s": clocks,
        "segments": seg_meta,
        "scaler": scaler,
        "constant_columns": constant,
        "split": {"method": split_note, "val_frac": s.val_frac, "seed": s.seed,
                  "train_rows": int((labels == "train").sum()), "val_rows": int((labels == "val").sum())},
        "platform": s.robot.name, "platform_sha256": s.robot.digest(),
        "settings": {k: (v.value if isinstance(v, Enum) else v) for k, v in asdict(s).items()
                     if k not in ("topics", "platform")},
        "warnings": warnings,
    }
    meta.update(frames[0].attrs.get("notes", {}))
    frame.attrs = {}
    return Table(frame, meta)


def _driven(row: pd.DataFrame, geo: Any, v: np.ndarray, om: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The wheel speeds the onset terms read: the table's, or a car's rear axle's from its motion."""
    wl, wr = row[C.WHEEL_L].to_numpy(), row[C.WHEEL_R].to_numpy()
    return geo.wheel_speeds(v, om) if np.isnan(wl).all() else (wl, wr)


def _battery_series(d: RunStreams, bname: str, s: IngestSettings,
                    warnings: list[str]) -> tuple[Series, Series, Series, Series | None, str]:
    """The run's cleaned power, current (discharge positive), voltage and percentage, and how the
    current's sign was read."""
    bat, pw = d.battery, d.power
    if "voltage" in pw.y:
        power_t, current, volt = pw.t, pw.y["current"], pw.y["voltage"]
    else:                                        # a current topic of its own: the battery voltage at its stamps
        cs = clean(pw.t, pw.y["current"], s.current_topic or "current", warnings)
        vs = clean(bat.t, bat.y["voltage"], bname + ".voltage", [])    # reported once, below
        power_t, current, volt = cs.t, cs.y, np.interp(cs.t, vs.t, vs.y)
    power_raw, current_dp, sign_note = derive.power_with_sign(volt, current)
    P = clean(power_t, power_raw, f"{bname} (power)", warnings)
    I = clean(power_t, current_dp, f"{bname} (current)", [])    # same stamps: reported once, above
    V = clean(bat.t, bat.y["voltage"], f"{bname}.voltage", [] if d.power_on_battery else warnings)
    pct = clean(bat.t, bat.y["percentage"], f"{bname}.percentage", []) \
        if np.isfinite(bat.y["percentage"]).any() else None
    return P, I, V, pct, sign_note


def _resample_run(d: RunStreams, roles: dict[Role, str], s: IngestSettings, warnings: list[str],
                  clocks: dict[str, float], run_index: int, seg0: int) -> tuple[pd.DataFrame, list[dict[str, Any]]]:
    if s.time is TimeBase.header:
        used = {n: o for n, o in clocks.items() if n in roles.values()}
        if used and max(used.values()) - min(used.values()) > CLOCK_OFFSET_S:
            detail = ", ".join(f"{n} {o:+.6g} s" for n, o in sorted(used.items()))
            raise IngestError(f"{d.where}: clock mismatch — header stamps of the role topics sit in different "
                              f"clocks (log time minus header: {detail}); use --time-base log")
    P, I, V, pct, sign_note = _battery_series(d, roles.get(Role.battery_voltage) or roles[Role.battery], s, warnings)
    odom = clean(d.odom.t, np.column_stack([d.odom.y["v"], d.odom.y["omega"]]), roles[Role.odom], warnings)
    cont = [P, V, odom]
    wheels = imu = None
    if d.joints is not None:
        wheels = clean(d.joints.t, d.joints.y["wheels"], roles[Role.joint_states], warnings)
        cont.append(wheels)
    if d.imu is not None:
        imu = clean(d.imu.t, d.imu.y["ax"], roles[Role.imu], warnings)
        cont.append(imu)
    for sr, name in ((P, "battery"), (odom, "odom")):
        if sr.t.size < 2:
            raise IngestError(f"{d.where}: {name} has fewer than two valid samples")
    start = max(x.t[0] for x in cont)
    end = min(x.t[-1] for x in cont)
    if not end > start:
        raise IngestError(f"{d.where}: the role topics never overlap in time "
                          f"({', '.join(f'{x.t[0]:.3f}..{x.t[-1]:.3f}' for x in cont)}); clock mismatch?")
    segs = find_segments(cont, start, end, s.max_gap_s)
    t0 = start
    rows: list[pd.DataFrame] = []
    seg_meta: list[dict[str, Any]] = []
    notes: dict[str, Any] = {"current_sign": sign_note, "current_source": d.current_src}
    for _j, (a, b) in enumerate(segs):
        g = grid_for(a, b, s.rate_hz)
        if g.size < 2:
            continue
        seg = seg0 + len(seg_meta)
        seg_meta.append({"segment": seg, "run": run_index, "start_s": float(a - t0), "end_s": float(b - t0),
                         "rows": int(g.size), "epoch_start_s": float(a)})
        ov = resample_mean(odom, g, s.rate_hz)
        v, om = ov[:, 0], ov[:, 1]
        row = pd.DataFrame({C.T: g - t0, C.SEGMENT: seg, "run": run_index, C.V: v, C.OMEGA: om})
        if wheels is not None:
            wl = resample_mean(wheels, g, s.rate_hz)
            factor, unit_note = derive.wheel_speed_unit(wl.mean(axis=1), v, s.robot.geometry.wheel_radius_m)
            notes["joint_states_unit"] = unit_note
            row[C.WHEEL_L], row[C.WHEEL_R] = wl[:, 0] * factor, wl[:, 1] * factor
        else:
            row[C.WHEEL_L], row[C.WHEEL_R] = s.robot.geometry.derived_wheel_speeds(v, om)
            notes["joint_states_unit"] = ("no joint_states: a car's wheel speeds are not derived (one drive motor)"
                                          if s.robot.geometry.drive is Drive.ackermann else
                                          "no joint_states: wheel speeds from v, omega (thesis eq. 3.5-3.6)")
        if imu is not None:
            ax = resample_mean(imu, g, s.rate_hz)
            still = (np.abs(v) < 1e-3) & (np.abs(om) < 1e-3)
            bias = float(np.median(ax[still])) if still.sum() >= 10 else 0.0
            row[C.ACC] = ax - bias
            notes["acceleration"] = f"IMU x acceleration, cell-averaged, bias {bias:+.4f} m/s^2 removed (standstill)"
        else:
            row[C.ACC] = derive.derivative(v, s.rate_hz)
            notes["acceleration"] = "derivative of odometry speed (Savitzky-Golay)"
        row[C.ALPHA] = derive.derivative(om, s.rate_hz)
        row[C.MOVING], row[C.TURNING] = s.robot.geometry.onset(*_driven(row, s.robot.geometry, v, om), om)
        row[C.VOLTAGE] = resample_mean(V, g, s.rate_hz)
        row[C.CURRENT] = resample_mean(I, g, s.rate_hz)
        row[C.POWER] = resample_mean(P, g, s.rate_hz)
        row[C.SOC] = _soc(row, pct, s, notes, warnings, np.interp(pct.t, V.t, V.y) if pct is not None else None)
        if d.cmd is not None:
            cmd = clean(d.cmd.t, np.column_stack([d.cmd.y["v"], d.cmd.y["omega"]]), roles[Role.cmd_vel], [])
            held = resample_hold(cmd, g)
            row["cmd_v_mps"], row["cmd_omega_radps"] = held[:, 0], held[:, 1]
        rows.append(row)
    if not rows:
        raise IngestError(f"{d.where}: no segment longer than two grid steps (gaps > {s.max_gap_s} s everywhere)")
    frame = pd.concat(rows, ignore_index=True)
    frame.attrs["notes"] = notes
    return frame, seg_meta


def _soc(row: pd.DataFrame, pct: Series | None, s: IngestSettings, notes: dict[str, Any],
         warnings: list[str], pct_volt: np.ndarray | None = None) -> np.ndarray:
    g = row[C.T].to_numpy()
    volt = row[C.VOLTAGE].to_numpy()
    method = s.soc
    if method in (SocMethod.auto, SocMethod.percentage) and pct is not None:
        p_grid = np.interp(g, pct.t - pct.t[0] + g[0], pct.y) if pct.t.size else np.full(g.shape, np.nan)
        # told apart on the battery messages themselves, where percentage and voltage share a stamp
        soc, why = derive.soc_from_percentage(pct.y, pct_volt) if pct_volt is not None else (None, "")
        if soc is not None:
            soc, why = derive.soc_from_percentage(p_grid, volt)
        if soc is not None:
            notes["soc"] = why
            return soc
        if method is SocMethod.percentage:
            raise IngestError(f"--soc percentage: {why}; use --soc auto, coulomb or voltage")
        notes["soc_percentage_rejected"] = why
    elif method is SocMethod.percentage:
        raise IngestError("--soc percentage: the battery topic carries no percentage; use --soc auto")
    b = s.robot.battery
    thesis_pack = b.thesis_pack                  # the thesis's voltage map is for its 3S LiPo
    if method in (SocMethod.auto, SocMethod.coulomb):
        head = volt[: max(1, int(5 * s.rate_hz))]
        if thesis_pack:
            soc0 = float(derive.soc_from_voltage(head, s.rate_hz, s.soc_voltage_range).mean())
            start = f"voltage map {s.soc_voltage_range[0]}-{s.soc_voltage_range[1]} V at the start"
        else:
            head_i = row[C.CURRENT].to_numpy()[: head.size]    # (discharge positive)
            rest_v = float(np.median(b.ocv_under_load(head, head_i)))
            soc0 = b.soc_at_ocv(rest_v)
            start = (f"the {b.chemistry} pack's open-circuit curve at {rest_v:.2f} V, the first 5 s' voltage with "
                     f"the sag across its {b.internal_resistance_ohm:g} ohm added back")
        capacity = s.capacity_ah if s.capacity_ah is not None else b.capacity_ah
        notes["soc"] = f"coulomb counting with capacity {capacity} Ah from SoC {soc0:.3f} ({start})"
        soc, _clipped = derive.soc_coulomb_checked(g, row[C.CURRENT].to_numpy(), soc0, capacity, "the log")
        return soc
    if not thesis_pack:
        from scipy.ndimage import median_filter

        size = max(1, int(5 * s.rate_hz) | 1)
        smooth = median_filter(volt, size=size, mode="nearest") if volt.size >= size else volt
        notes["soc"] = f"the {b.chemistry} pack's open-circuit curve (median-smoothed voltage)"
        return np.interp(smooth / b.cells_series, b.ocv_cell_v, b.ocv_soc)
    notes["soc"] = f"voltage map {s.soc_voltage_range[0]}-{s.soc_voltage_range[1]} V (median-smoothed)"
    return derive.soc_from_voltage(volt, s.rate_hz, s.soc_voltage_range)
