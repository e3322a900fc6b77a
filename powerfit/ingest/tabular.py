"""Tabular logs read through a recipe (:mod:`powerfit.ingest.recipe`) into the training table.

Each file is one run: real robots' exports restart their clock per file (BorealTC, REGBOT,
the M100 flights all start at 0 s), so files are never merged or averaged together; the
table's metadata lists every run with its source. Within a file, gaps longer than
``max_gap_s`` split segments. The roles are resampled onto the even grid by cell means (the
energy integral is kept), accelerations differentiated (Savitzky–Golay), wheel speeds and body
motion converted through the robot description's geometry, and SoC derived from the pack
(the robot description's, or the recipe's ``battery``): coulomb counting from the open-circuit
voltage of the first seconds, or from full where the voltage is only nominal.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from dataclasses import asdict, replace
from enum import Enum
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from powerfit.core import columns as C
from powerfit.core.errors import ConfigError, FormatError, IngestError
from powerfit.core.outputs import sha256_of
from powerfit.core.robot import Battery, RobotDescription, section_changes
from powerfit.core.table import TABLE_SCHEMA_VERSION, Split, Table, TableMeta, assign_split, minmax_scaler
from powerfit.core.version import __version__
from powerfit.ingest import derive
from powerfit.ingest.checks import check_clock, check_power, robot_warnings
from powerfit.ingest.join import RunFiles, find_runs, join_frames
from powerfit.ingest.recipe import Recipe, Signal, delimiter_regex
from powerfit.ingest.resample import clean, find_segments, grid_for, resample_mean

__all__ = ["ingest_with_recipe", "log_file", "read_tabular"]

_MAX_FILE_BYTES = 2 << 30
#: Seconds of the start whose voltage gives the first SoC (coulomb counting starts there).
_SOC0_WINDOW_S = 5.0


def _sniff(path: Path, comment: str | None) -> str:
    with path.open("r", encoding="utf-8", errors="replace") as f:
        for line in f:
            if line.strip() and not (comment and line.lstrip().startswith(comment)):
                return "," if "," in line else ";" if ";" in line else "\t" if "\t" in line else r"\s+"
    raise FormatError(f"{path}: no data rows")


def log_file(path: Path) -> Path:
    """The file a path names: a run folder of ``powerfit nav`` stands for its ``log.parquet``."""
    return path / "log.parquet" if path.is_dir() and (path / "log.parquet").is_file() else path


def read_tabular(path: Path, recipe: Recipe, needed: set[str] | None = None) -> pd.DataFrame:
    """The file's columns, numeric where they can be; refuses a file that lacks a column the recipe
    reads from it (``needed``; default every column it names). Delimited text, or Parquet (a
    ``.parquet`` file, such as a run folder's log)."""
    if not path.is_file():
        raise FormatError(f"{path}: no such file" + (" (a folder; give its log files, or a run folder of "
                                                     "`powerfit nav` with its log.parquet)" if path.is_dir() else ""))
    if path.stat().st_size > _MAX_FILE_BYTES:
        raise FormatError(f"{path}: {path.stat().st_size} bytes is too large for a tabular log")
    if path.suffix.lower() == ".parquet":
        return _checked_columns(_read_parquet(path), path, recipe, needed)
    sep = delimiter_regex(recipe) or _sniff(path, recipe.comment)
    kw: dict[str, Any] = {"sep": sep, "comment": recipe.comment, "skipinitialspace": True}
    if not recipe.header:        # trailing separators and extra columns beyond the named ones are ignored
        kw.update(header=None, names=list(recipe.names), usecols=range(len(recipe.names)), index_col=False)
    try:
        df = pd.read_csv(path, engine="c" if sep != r"\s+" or recipe.header else "python", **kw)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError, ValueError) as err:
        raise FormatError(f"{path}: not a {recipe.delimiter}-separated table as recipe {recipe.name!r} expects "
                          f"({str(err).splitlines()[0]})") from err
    return _checked_columns(df, path, recipe, needed)


def _read_parquet(path: Path) -> pd.DataFrame:
    import pyarrow as pa

    try:
        return pd.read_parquet(path)
    except (pa.ArrowException, OSError, ValueError) as err:
        raise FormatError(f"{path}: not a readable Parquet file ({str(err).splitlines()[0]})") from err


def _checked_columns(df: pd.DataFrame, path: Path, recipe: Recipe, needed: set[str] | None = None) -> pd.DataFrame:
    df.columns = [str(c).strip() for c in df.columns]
    missing = sorted((recipe.columns_used() if needed is None else needed) - set(df.columns))
    if missing:
        raise ConfigError(f"{path}: recipe {recipe.name!r} names column {missing[0]!r}, which the file lacks; "
                          f"its columns: {', '.join(df.columns[:40])}")
    return df


def _values(sig: Signal, df: pd.DataFrame, path: Path) -> np.ndarray:
    def col(name: str) -> np.ndarray:
        return pd.to_numeric(df[name], errors="coerce").to_numpy(float)

    n = len(df)
    if sig.kind == "nominal":
        return np.full(n, float(sig.nominal or 0.0))
    if sig.kind == "folder":
        parts = [p.upper() for p in path.parts]
        for k, cat in enumerate(sig.categories):
            if cat.upper() in parts:
                return np.full(n, float(k))
        raise ConfigError(f"{path}: no folder of the path is one of {', '.join(sig.categories)} "
                          "(the recipe numbers runs by their folder); move the file or edit the recipe")
    if sig.kind == "lookup":
        return np.full(n, _lookup(path, *sig.lookup) * sig.scale + sig.offset)
    if sig.kind == "labels":
        names = df[sig.columns[0]].astype(str).str.strip()
        index = {c: float(k) for k, c in enumerate(sig.categories)}
        unknown = sorted(set(names.unique()) - set(index))
        if unknown:
            raise ConfigError(f"{path}: column {sig.columns[0]!r} holds {unknown[0]!r}, which the recipe's classes "
                              f"({', '.join(sig.categories)}) do not name; add it to classes")
        return names.map(index).to_numpy(float)
    cols = [col(c) for c in sig.columns]
    if sig.kind == "column":
        raw = cols[0]
    elif sig.kind == "sum":
        raw = np.sum(cols, axis=0)
    elif sig.kind == "mean":
        raw = np.mean(cols, axis=0)
    elif sig.kind == "hypot":
        raw = np.sqrt(np.sum(np.square(cols), axis=0))
    else:                                  # products: motor-side V·I, summed over the motors
        raw = np.sum([u * i for u, i in zip(cols[::2], cols[1::2], strict=True)], axis=0)
    return raw * sig.scale + sig.offset


def _lookup(log: Path, table: str, key: str, value: str) -> float:
    """The ``value`` of the side table's row whose ``key`` names this log (its file name)."""
    side = (log.parent / table).resolve()
    frame = _side_table(side, side.stat().st_mtime_ns if side.is_file() else 0)
    if frame is None:
        raise ConfigError(f"{log}: the recipe looks up {value!r} in {side}, which is not a readable CSV file; "
                          "put it beside the logs or fix lookup.file")
    for col in (key, value):
        if col not in frame.columns:
            raise ConfigError(f"{side}: no column {col!r} for the recipe's lookup; its columns: "
                              f"{', '.join(map(str, frame.columns[:40]))}")
    keys = frame[key].astype(str).str.strip().str.removesuffix(".0")
    hit = frame.loc[keys == log.stem, value]
    if hit.empty:
        raise ConfigError(f"{side}: no row with {key} = {log.stem!r} (the log's file name); add one or "
                          "leave the feature out of the recipe")
    got = pd.to_numeric(hit.iloc[0], errors="coerce")
    if not np.isfinite(got):
        raise ConfigError(f"{side}: {value} of {key} = {log.stem!r} is {hit.iloc[0]!r}, not a number")
    return float(got)


@functools.lru_cache(maxsize=8)
def _side_table(path: Path, mtime_ns: int) -> pd.DataFrame | None:
    try:
        return pd.read_csv(path, skipinitialspace=True)
    except (OSError, ValueError, pd.errors.ParserError, UnicodeDecodeError):
        return None


def _battery(recipe: Recipe, platform: RobotDescription) -> Battery:
    if not recipe.battery:
        return platform.battery
    changes = section_changes(recipe.source, "battery", recipe.battery)     # as a robot file's battery is checked
    changes.setdefault("internal_resistance_ohm", 0.0)   # another pack: not the robot's resistance (none known)
    try:
        return replace(platform.battery, ocv_soc=(), ocv_cell_v=(), **changes)
    except (TypeError, ConfigError) as err:
        raise ConfigError(f"{recipe.source}: {err}") from err


def _current(sig: dict[str, np.ndarray], volt: np.ndarray) -> np.ndarray:
    """The battery current (discharge positive): the recipe's own, or its power over the voltage."""
    return sig["current"] if "current" in sig else sig["power"] / volt


def _trim_stretches(inside: np.ndarray, t: np.ndarray, trim_s: float) -> np.ndarray:
    """``inside`` less the rows within ``trim_s`` of the first or last time of their unbroken
    stretch of rows inside (file order); a row whose time is not finite is left out."""
    out = np.zeros_like(inside)
    idx = np.flatnonzero(inside)
    if not idx.size:
        return out
    stretch = np.cumsum(np.r_[True, np.diff(idx) > 1])       # the stretch of each row inside
    tt = pd.Series(np.where(np.isfinite(t[idx]), t[idx], np.nan))
    first = tt.groupby(stretch).transform("min").to_numpy()
    last = tt.groupby(stretch).transform("max").to_numpy()
    out[idx] = (tt.to_numpy() >= first + trim_s) & (tt.to_numpy() <= last - trim_s)
    return out


def _joined(run: RunFiles, recipe: Recipe, warnings: list[str]) -> pd.DataFrame:
    """A joined recipe's run: each of its files read, on the base file's rows."""
    assert recipe.join is not None
    frames, times = {}, {}
    for m in recipe.join.members:
        df = read_tabular(run.files[m.name], recipe, recipe.member_columns(m.name))
        frames[m.name] = df
        clock = m.time or recipe.time.columns[0]
        times[m.name] = pd.to_numeric(df[clock], errors="coerce").to_numpy(float) * recipe.time.scale
    return join_frames(frames, times, recipe.join, recipe.time.columns[0], run.where, warnings)


def _run(path: Path, k: int, recipe: Recipe, platform: RobotDescription, battery: Battery, rate_hz: float,
         max_gap_s: float, capacity_ah: float | None, seg0: int, warnings: list[str],
         notes: dict[str, Any], frame: pd.DataFrame | None = None) -> tuple[pd.DataFrame, list[dict[str, Any]]]:
    df = read_tabular(path, recipe) if frame is None else frame
    if df.empty:
        raise IngestError(f"{path}: no rows below its header; is it the export you meant?")
    start_v = None                 # the pack's open circuit over the first seconds, before any row is left out
    vsig = recipe.signals.get("voltage")
    if vsig is not None and vsig.kind != "nominal":
        t_all, v_all = _values(recipe.time, df, path), _values(vsig, df, path)
        head = np.isfinite(t_all) & np.isfinite(v_all) & (t_all <= np.nanmin(t_all) + _SOC0_WINDOW_S)
        if head.any():             # the sag across the pack's resistance added back, over the same rows
            first = df.loc[head]
            i0 = _current({r: _values(recipe.signals[r], first, path) for r in ("current", "power")
                           if r in recipe.signals}, v_all[head])
            start_v = float(np.median(battery.ocv_under_load(v_all[head], i0)))
    if recipe.keep is not None:
        keep = recipe.keep
        x = pd.to_numeric(df[keep.column], errors="coerce").to_numpy(float)
        inside = (np.isfinite(x) & (x >= (keep.lo if keep.lo is not None else -np.inf))
                  & (x <= (keep.hi if keep.hi is not None else np.inf)))
        if not inside.any():
            raise IngestError(f"{path}: the recipe's keep ({keep.describe()}) leaves no row; widen its min and max "
                              f"or check the column")
        if keep.trim_s > 0:
            inside = _trim_stretches(inside, _values(recipe.time, df, path), keep.trim_s)
            if not inside.any():
                raise IngestError(f"{path}: keep.trim_s {keep.trim_s:g} leaves no row: every stretch of "
                                  f"{keep.describe(trim=False)} is shorter than twice that; lower trim_s")
        df = df.loc[inside].reset_index(drop=True)
    geo = platform.geometry
    t_raw = _values(recipe.time, df, path)
    sig = {role: _values(s, df, path) for role, s in recipe.signals.items()}
    if "v" in sig and "omega" in sig:
        v, om = sig["v"], sig["omega"]
        wheels = (sig["wheel_left"], sig["wheel_right"]) if "wheel_left" in sig else geo.derived_wheel_speeds(v, om)
    else:
        lin = recipe.signals["wheel_left"].linear
        wl, wr = sig["wheel_left"], sig["wheel_right"]
        gl, gr = (wl, wr) if lin else (wl * geo.wheel_radius_m, wr * geo.wheel_radius_m)
        v, om = geo.body_motion(gl, gr)
        wheels = (wl / geo.wheel_radius_m, wr / geo.wheel_radius_m) if lin else (wl, wr)
    volt = sig.get("voltage", np.full(len(df), np.nan))
    current = _current(sig, volt)
    power = sig["power"] if "power" in sig else volt * current
    values = {name: _values(s, df, path) for name, s in recipe.features.items()}
    extras = {col: values[name] if level is None else (values[name] == level).astype(float)
              for col, (name, level) in recipe.feature_columns().items()}
    names = [C.V, C.OMEGA, C.WHEEL_L, C.WHEEL_R, C.VOLTAGE, C.CURRENT, C.POWER, *extras]
    no_wheels = bool(np.isnan(np.asarray(wheels[0], float)).all())     # a car: none logged, none derived
    if no_wheels:
        wheels = (np.zeros(len(df)), np.zeros(len(df)))                # (kept out of the finite-row check)
    y = np.column_stack([v, om, wheels[0], wheels[1], volt, current, power, *extras.values()])
    check_clock(t_raw, str(path), recipe.time.unit or "s", recipe.time.scale, max_gap_s, warnings)
    series = clean(t_raw, y, str(path), warnings)
    if series.t.size < 2:
        raise IngestError(f"{path}: fewer than two rows with every mapped column finite")
    epoch = float(np.median(series.t)) > 1e8
    segs = find_segments([series], float(series.t[0]), float(series.t[-1]), max_gap_s)
    rows: list[pd.DataFrame] = []
    meta: list[dict[str, Any]] = []
    t0 = float(series.t[0])
    for a, b in segs:
        g = grid_for(a, b, rate_hz)
        if g.size < 2:
            continue
        seg = seg0 + len(meta)
        meta.append({"segment": seg, "run": k, "start_s": float(a - t0), "end_s": float(b - t0), "rows": int(g.size),
                     "epoch_start_s": float(a) if epoch else None})
        m = resample_mean(series, g, rate_hz)
        row = pd.DataFrame({C.T: g - t0, C.SEGMENT: seg, "run": k} | {n: m[:, i] for i, n in enumerate(names)})
        row[C.ACC] = derive.derivative(row[C.V].to_numpy(), rate_hz)
        row[C.ALPHA] = derive.derivative(row[C.OMEGA].to_numpy(), rate_hz)
        wl_, wr_ = row[C.WHEEL_L].to_numpy(), row[C.WHEEL_R].to_numpy()
        if no_wheels:                    # a car: the onset from its rear axle's speeds, from its motion
            wl_, wr_ = geo.wheel_speeds(row[C.V].to_numpy(), row[C.OMEGA].to_numpy())
            row[C.WHEEL_L] = row[C.WHEEL_R] = np.nan
        row[C.MOVING], row[C.TURNING] = geo.onset(wl_, wr_, row[C.OMEGA].to_numpy())
        rows.append(row)
    if not rows:
        raise IngestError(f"{path}: no segment longer than two grid steps at {rate_hz} Hz (gaps > {max_gap_s} s)")
    frame = pd.concat(rows, ignore_index=True)
    frame[C.SOC] = _soc(frame, path, recipe, battery, capacity_ah, rate_hz, notes, start_v)
    if not recipe.wheels:                 # (a drone's: no wheels, so no share of them turning either)
        frame = frame.drop(columns=[C.WHEEL_L, C.WHEEL_R, C.MOVING])
    return frame, meta


def _soc(frame: pd.DataFrame, path: Path, recipe: Recipe, battery: Battery, capacity_ah: float | None,
         rate_hz: float, notes: dict[str, Any], start_v: float | None) -> np.ndarray:
    """Coulomb counting over the whole run from the open-circuit SoC of its first seconds (or
    from full where the voltage is nominal); outside [0, 1] is an error naming the capacity."""
    cap = capacity_ah if capacity_ah is not None else battery.capacity_ah
    nominal = recipe.signals.get("voltage") is not None and recipe.signals["voltage"].kind == "nominal"
    volt = frame[C.VOLTAGE].to_numpy()
    if nominal:
        soc0, start = 1.0, "a full pack (the voltage is nominal, so it cannot tell)"
    else:
        head = max(1, int(_SOC0_WINDOW_S * rate_hz))
        v0 = start_v if start_v is not None else \
            float(np.median(battery.ocv_under_load(volt[:head], frame[C.CURRENT].to_numpy()[:head])))
        soc0 = battery.soc_at_ocv(v0)
        start = (f"{soc0:.3f}, the {battery.chemistry} pack's open-circuit SoC at {v0:.2f} V "
                 f"(the sag across its {battery.internal_resistance_ohm:g} ohm added back)")
    soc, clipped = derive.soc_coulomb_checked(frame[C.T].to_numpy(), frame[C.CURRENT].to_numpy(), soc0, cap,
                                              str(path))
    notes["soc"] = (f"coulomb counting with capacity {cap:g} Ah, each run from " +
                    ("a full pack (the voltage is nominal, so it cannot tell)" if nominal else
                     f"the {battery.chemistry} pack's open-circuit SoC at its first {_SOC0_WINDOW_S:g} s"))
    run_note = f"from {start}" + (f"; clipped to [0, 1] (it ran {clipped[0]:.3f}..{clipped[1]:.3f}, within the "
                                  "start's uncertainty)" if clipped else "")
    notes.setdefault("soc_runs", {})[str(path)] = run_note
    return soc


def ingest_with_recipe(paths: Sequence[Path | str], recipe: Recipe, platform: RobotDescription, *,
                       rate_hz: float = 10.0, split: Split = Split.run, val_frac: float = 0.3, seed: int = 0,
                       max_gap_s: float = 0.5, capacity_ah: float | None = None,
                       settings: Any = None, progress: Callable[[str], None] | None = None) -> Table:
    """One training table from tabular logs, one run per file."""
    say = progress or (lambda _m: None)
    battery = _battery(recipe, platform)
    warnings: list[str] = []
    notes: dict[str, Any] = {}
    frames: list[pd.DataFrame] = []
    segs: list[dict[str, Any]] = []
    runs: list[dict[str, Any]] = []
    joined = find_runs([Path(p) for p in paths], recipe.join) if recipe.join is not None else None
    files = [log_file(Path(p)) for p in paths] if joined is None else \
        [r.files[recipe.join.base] for r in joined]      # type: ignore[union-attr]
    for k, path in enumerate(files):
        say(f"reading {path} ({k + 1} of {len(files)})")
        frame, run_segs = _run(path, k, recipe, platform, battery, rate_hz, max_gap_s, capacity_ah, len(segs),
                               warnings, notes, None if joined is None else _joined(joined[k], recipe, warnings))
        frames.append(frame)
        segs.extend(run_segs)
        runs.append({"run": k, "source": str(path) if joined is None else joined[k].where, "rows": len(frame),
                     "duration_s": float(frame[C.T].max() - frame[C.T].min()),
                     "soc": notes.get("soc_runs", {}).get(str(path), "")})
    if joined is not None:                 # every file of every run is a source
        files = [f for r in joined for f in r.files.values()]
    frame = pd.concat(frames, ignore_index=True)
    groups = frame["run"].to_numpy() if split is Split.run and len(files) >= 3 else frame[C.SEGMENT].to_numpy()
    labels, note = assign_split(groups, frame[C.T].to_numpy(), split, val_frac, seed)
    if split is Split.run and len(files) >= 3:
        note = "run (whole files held out)"
    frame[C.SPLIT] = labels
    scaler, constant = minmax_scaler(frame, labels == "train")
    for c in constant:
        warnings.append(f"column {c} is constant on the training rows; kept, flagged, excluded from default features")
    where = ", ".join(str(p) for p in files[:3]) + (" ..." if len(files) > 3 else "")
    check_power(frame, where)
    warnings += robot_warnings(frame, platform, where)
    v = recipe.signals.get("voltage")
    power_source = ("motor-side V*I summed over the motors (the electronics are not included)"
                    if "power" in recipe.signals and recipe.signals["power"].kind == "products" else
                    "the log's power column" if "power" in recipe.signals else "battery voltage x current")
    meta: TableMeta = {
        "schema_version": TABLE_SCHEMA_VERSION, "powerfit_version": __version__,
        "sources": [{"path": str(p), "sha256": sha256_of(p), "format": f"tabular ({recipe.name})"} for p in files],
        "topics": {role: s.describe() for role, s in recipe.signals.items()},
        "rate_hz": rate_hz, "time_base": "log", "clock_offsets_s": {}, "segments": segs, "scaler": scaler,
        "constant_columns": constant,
        "split": {"method": note, "val_frac": val_frac, "seed": seed, "train_rows": int((labels == "train").sum()),
                  "val_rows": int((labels == "val").sum())},
        "platform": platform.name, "platform_sha256": platform.digest(),
        "settings": {key: (val.value if isinstance(val, Enum) else val) for key, val in asdict(settings).items()
                     if key not in ("topics", "platform")} if settings is not None else {},
        "warnings": warnings,
        "current_sign": "as the recipe gives it (discharge positive)",
        "current_source": power_source,
        "acceleration": "derivative of the speed (Savitzky-Golay)",
        "joint_states_unit": "from the recipe" if "wheel_left" in recipe.signals else "from v, omega and the geometry",
        "soc": notes.get("soc", ""),
        "recipe": {"name": recipe.name, "source": recipe.source,
                   "features": {n: f.describe() for n, f in recipe.features.items()},
                   "keep": recipe.keep.describe() if recipe.keep is not None else "every row"},
        "runs": runs, "voltage_nominal": v is not None and v.kind == "nominal", "power_source": power_source,
    }
    frame.attrs = {}
    return Table(frame, meta)
