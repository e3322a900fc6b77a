"""One run, several files: a recipe's ``join`` section puts the files of one run on one clock.

A robot that logs its power, odometry and IMU to separate files (an F1TENTH-class car's
``power.csv``, ``odom.csv``, ``imu.csv``; BorealTC's ``imu_XX.csv`` beside ``pro_XX.csv``)
is read as one run per folder::

    join:
      files:
        power: power*.csv                  # a glob in the run's folder
        odom: odom*.csv
        imu: {pattern: imu*.csv, time: stamp}   # this file's clock is its stamp column
      base: power                          # whose rows the run keeps (default: the first file)
      method: interpolate                  # or nearest
      tolerance_s: 0.05                    # farther from any of a file's samples: none of its values

Signals then name a file's column as ``FILE.COLUMN`` (``v: {column: odom.vx, unit: m/s}``);
the recipe's ``time`` names each file's clock column (a file may name its own), in one unit.
``ingest DIR --recipe R.yaml`` reads a folder as one run, and a folder of such folders as
several; a pattern with ``{run}`` (``"pro_{run}.csv"`` and ``"imu_{run}.csv"``, quoted in YAML)
pairs the files of several runs in one folder by what ``{run}`` stands for.

Each base row takes each other file's values at its time — interpolated linearly between the two
samples around it, or the nearest sample's — where that file has a sample within ``tolerance_s``;
elsewhere those values are missing and the row is dropped (counted in the warnings). Files with no
common time are refused, naming each file's span.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from powerfit.core.errors import ConfigError, IngestError
from powerfit.core.numbers import brief, finite_number

__all__ = ["Join", "Member", "RunFiles", "find_runs", "join_frames", "join_from_dict"]

METHODS = ("interpolate", "nearest")
#: the widest join tolerance: samples a minute apart are not one moment
MAX_TOLERANCE_S = 60.0
KEY = "{run}"


@dataclass(frozen=True, slots=True)
class Member:
    """One file of a run: its name in the recipe, its glob, its clock column (None: the recipe's)."""

    name: str
    pattern: str
    time: str | None = None


@dataclass(frozen=True, slots=True)
class Join:
    members: tuple[Member, ...]
    base: str
    method: str = "interpolate"
    tolerance_s: float = 0.1

    @property
    def keyed(self) -> bool:
        return KEY in self.members[0].pattern

    def member(self, name: str) -> Member:
        return next(m for m in self.members if m.name == name)


@dataclass(frozen=True, slots=True)
class RunFiles:
    """The files of one run, by member name, and how the run is named in messages and the table."""

    where: str
    files: dict[str, Path]


def join_from_dict(raw: Any, source: str) -> Join | None:
    """A recipe's ``join`` section read (None where it has none)."""
    if raw is None:
        return None
    shape = "join is {files: {NAME: PATTERN or {pattern: P, time: COLUMN}}, base: NAME, method: interpolate|nearest, " \
            "tolerance_s: SECONDS}"
    if not isinstance(raw, dict) or set(raw) - {"files", "base", "method", "tolerance_s"} or \
            not isinstance(raw.get("files"), dict) or len(raw["files"]) < 2:
        raise ConfigError(f"{source}: {shape}, with two files or more")
    members = []
    for name, spec in raw["files"].items():
        if not (isinstance(name, str) and name.isidentifier()):
            raise ConfigError(f"{source}: join.files.{brief(name)}: a file's name is an identifier (letters, digits, _)")
        if isinstance(spec, str):
            spec = {"pattern": spec}
        if not (isinstance(spec, dict) and isinstance(spec.get("pattern"), str) and spec["pattern"]
                and set(spec) <= {"pattern", "time"} and isinstance(spec.get("time", ""), str)):
            raise ConfigError(f"{source}: join.files.{name}: a glob (power*.csv), or {{pattern: GLOB, time: COLUMN}}")
        pattern = spec["pattern"]
        if "/" in pattern or "\\" in pattern or pattern.count(KEY) > 1:
            raise ConfigError(f"{source}: join.files.{name} {brief(pattern)}: a file name in the run's folder, "
                              f"with {KEY} at most once")
        members.append(Member(name, pattern, spec.get("time")))
    if len({KEY in m.pattern for m in members}) > 1:
        raise ConfigError(f"{source}: join.files: {KEY} pairs the files of each run, so every pattern takes it "
                          "or none does")
    base = raw.get("base", members[0].name)
    if base not in {m.name for m in members}:
        raise ConfigError(f"{source}: join.base {brief(base)}: one of the files ({', '.join(m.name for m in members)})")
    method = raw.get("method", "interpolate")
    if method not in METHODS:
        raise ConfigError(f"{source}: join.method {brief(method)}: choose {' or '.join(METHODS)}")
    tol = raw.get("tolerance_s", 0.1)
    if not (finite_number(tol) and not isinstance(tol, bool) and 0 < tol <= MAX_TOLERANCE_S):
        raise ConfigError(f"{source}: join.tolerance_s {brief(tol)}: seconds, above 0 and at most {MAX_TOLERANCE_S:g}")
    return Join(tuple(members), str(base), str(method), float(tol))


def _key_regex(pattern: str) -> re.Pattern[str]:
    body = re.escape(pattern).replace(re.escape(KEY), "(?P<run>.+)").replace(r"\*", ".*").replace(r"\?", ".")
    return re.compile(body)


def _runs_in(folder: Path, join: Join) -> list[RunFiles]:
    base = join.member(join.base)
    if join.keyed:
        rx = _key_regex(base.pattern)
        keys = sorted(hit.group("run") for p in folder.iterdir() if p.is_file() and (hit := rx.fullmatch(p.name)))
        runs = []
        for key in keys:
            files = {}
            for m in join.members:
                hits = sorted(folder.glob(m.pattern.replace(KEY, key)))
                if len(hits) != 1:
                    raise IngestError(f"{folder}: {base.pattern.replace(KEY, key)} has "
                                      f"{'no' if not hits else len(hits)} {m.pattern.replace(KEY, key)} beside it "
                                      f"(join.files.{m.name}); each run needs one file of each")
                files[m.name] = hits[0]
            runs.append(RunFiles(f"{folder}/{base.pattern.replace(KEY, key)}", files))
        return runs
    files = {}
    for m in join.members:
        hits = sorted(p for p in folder.glob(m.pattern) if p.is_file())
        if not hits and m.name == join.base:
            return []                       # no run here (its folders may hold them)
        if not hits:
            raise IngestError(f"{folder}: no file matches join.files.{m.name} ({m.pattern}); this run's files: "
                              f"{', '.join(sorted(p.name for p in folder.iterdir() if p.is_file())[:8]) or 'none'}")
        if len(hits) > 1:
            raise IngestError(f"{folder}: {len(hits)} files match join.files.{m.name} ({m.pattern}: "
                              f"{', '.join(p.name for p in hits[:3])}); make the pattern name one file a run, or "
                              f"pair several runs' files with {KEY}")
        files[m.name] = hits[0]
    return [RunFiles(str(folder), files)]


def find_runs(paths: list[Path], join: Join) -> list[RunFiles]:
    """The runs ``paths`` hold: a folder is a run (or, with ``{run}``, several); a folder of folders,
    each of its folders."""
    runs: list[RunFiles] = []
    base = join.member(join.base)
    for path in paths:
        if not path.is_dir():
            raise IngestError(f"{path}: the recipe joins several files a run (join.files), so give the run's folder "
                              "(or a folder of run folders), not one file")
        found = _runs_in(path, join)
        if not found:
            for sub in sorted(p for p in path.iterdir() if p.is_dir()):
                found += _runs_in(sub, join)
        if not found:
            raise IngestError(f"{path}: no run in it: no file matches {base.pattern} (join.files.{base.name}), "
                              "in it or in its folders")
        runs += found
    return runs


def _at(t_base: np.ndarray, t: np.ndarray, y: np.ndarray, method: str, tolerance_s: float) -> np.ndarray:
    """``y`` (sampled at increasing ``t``) at each base time, NaN where no sample lies within the tolerance."""
    if t.size == 1:
        near, out = np.abs(t_base - t[0]), np.full(t_base.size, float(y[0]))
    else:
        hi = np.clip(np.searchsorted(t, t_base), 1, t.size - 1)
        lo = hi - 1
        d_lo, d_hi = np.abs(t_base - t[lo]), np.abs(t[hi] - t_base)
        near = np.minimum(d_lo, d_hi)
        out = y[np.where(d_lo <= d_hi, lo, hi)].astype(float) if method == "nearest" else np.interp(t_base, t, y)
    return np.where(near <= tolerance_s, out, np.nan)


def join_frames(frames: dict[str, pd.DataFrame], times: dict[str, np.ndarray], join: Join, time_column: str,
                where: str, warnings: list[str]) -> pd.DataFrame:
    """The run's files as one frame on the base file's rows: ``FILE.COLUMN`` for every column, and
    ``time_column`` the base's clock (as logged). ``times`` holds each file's clock in seconds."""
    base = join.base
    tb = times[base]
    out = {f"{base}.{c}": frames[base][c].to_numpy() for c in frames[base].columns}
    out[time_column] = frames[base][join.member(base).time or time_column].to_numpy()
    spans = {n: (float(np.nanmin(t)), float(np.nanmax(t))) for n, t in times.items() if np.isfinite(t).any()}
    for m in join.members:
        if m.name == base:
            continue
        t = times[m.name]
        ok = np.isfinite(t)
        order = np.argsort(t[ok], kind="stable")
        ts = t[ok][order]
        if ts.size == 0 or m.name not in spans or base not in spans:
            raise IngestError(f"{where}: join.files.{m.name} has no finite time stamps")
        for c in frames[m.name].columns:
            y = pd.to_numeric(frames[m.name][c], errors="coerce").to_numpy(float)[ok][order]
            out[f"{m.name}.{c}"] = _at(tb, ts, y, join.method, join.tolerance_s)
        covered = np.isfinite(_at(tb, ts, np.zeros(ts.size), join.method, join.tolerance_s))
        share = float(np.mean(covered)) if covered.size else 0.0
        if share == 0.0:
            (a0, a1), (b0, b1) = spans[base], spans[m.name]
            raise IngestError(f"{where}: {join.base} spans {a0:.6g}..{a1:.6g} s and {m.name} {b0:.6g}..{b1:.6g} s: no "
                              f"common time within join.tolerance_s {join.tolerance_s:g} s; are both on one clock "
                              "(and in the recipe's time unit)?")
        if share < 0.999:
            warnings.append(f"{where}: {100 * (1 - share):.1f} % of {base}'s rows have no {m.name} sample within "
                            f"{join.tolerance_s:g} s; they are left out")
    return pd.DataFrame(out)
