"""Log recipes: how the columns of any robot's tabular log become powerfit's roles.

A recipe (``powerfit ingest LOGS --recipe NAME|FILE.yaml``) names, for a delimited text log
(CSV, or whitespace-separated text with ``%`` or ``#`` comment headers), which column — or
which combination of columns — carries each role, in which unit:

``time``
    the clock (s, ms, us or ns; relative or epoch).
``v``, ``omega``
    body speed and yaw rate; or ``wheel_left``/``wheel_right`` (rad/s, or m/s of the tyre),
    from which the robot description's geometry gives both.
``current``
    battery current, one column or the sum of several (``sum: [curL, curR]``), discharge
    positive unless ``scale: -1``.
``voltage``
    battery voltage, or ``nominal: 24.0`` where the log has none (flagged in the table).
``power``
    electrical power directly, or ``products: [[uL, iL], [uR, iR]]``: motor-side V·I per motor,
    summed (flagged: it leaves out the electronics).
``features``
    extra inputs passed through to the table under their own names (climb rate, wind,
    terrain as a number from the file's folder (``one_hot: true`` adds a 0/1 column per folder,
    ``terrain_snow`` ...: levels a formula can weigh one by one), or from a column of names,
    row by row (``labels: terrain, classes: [asphalt, snow], one_hot: true``: a run log's terrain
    under the robot), or a per-run value from a side table:
    ``lookup: {file: ../parameters.csv, key: flight, value: payload}`` takes the ``payload``
    of the row whose ``flight`` is the log's file name, the file found beside the log).
``join``
    several files a run (power, odometry and IMU apart), joined by time; columns are then named
    ``FILE.COLUMN`` (:mod:`powerfit.ingest.join`).
``keep``
    ``{column: NAME, min: LOW, max: HIGH}``: only rows inside are used (a drone's flight, not
    its minutes on the ground with the motors idle); what is left out becomes gaps. With
    ``trim_s: SECONDS`` the first and last seconds of each unbroken stretch of rows inside are
    left out too (the motors spooling up before lift-off and down after touchdown); a single
    row outside the range mid-run ends a stretch, so it costs twice that around it.

Each signal takes ``column``/``sum``/``mean``/``hypot``/``products``/``nominal``/``folder``/``labels``/``lookup``,
``unit`` and optional ``scale`` and ``offset`` (applied after the unit). Units are parsed by
pint, the well-kept units library, so ``km/h``, ``mA``, ``deg/s`` or ``rpm`` all work; a unit
that is not of the role's dimension is refused. Bundled recipes live in
``powerfit/data/recipes``; a recipe may name its robot description (``platform``) and override
its pack (``battery``).
"""

from __future__ import annotations

import difflib
import functools
import re
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

from powerfit.core import columns as C
from powerfit.core.errors import ConfigError
from powerfit.core.numbers import brief, finite_number
from powerfit.core.yamlio import load_yaml, read_text
from powerfit.ingest.join import Join, join_from_dict

__all__ = ["ROLE_UNITS", "Recipe", "Signal", "bundled_recipes", "load_recipe", "unit_scale"]

#: Each role's canonical unit (what the table holds); a recipe's unit must convert to it.
ROLE_UNITS: dict[str, str] = {
    "time": "s", "v": "m/s", "omega": "rad/s", "wheel_left": "rad/s", "wheel_right": "rad/s",
    "current": "A", "voltage": "V", "power": "W",
}
#: Wheel speeds may also be given as the tyre's ground speed.
_WHEEL_LINEAR = "m/s"
#: the largest scale or offset a signal takes, and a nominal value other than a voltage
MAX_FACTOR = 1e9
#: the highest nominal pack voltage (V): an electric car's is 400-800 V
MAX_NOMINAL_VOLTAGE_V = 1000.0
_KINDS = ("column", "sum", "mean", "hypot", "products", "nominal", "folder", "labels", "lookup")
_MAX_BYTES = 1 << 20


@functools.cache
def _registry() -> Any:
    import pint

    return pint.UnitRegistry()


#: A unit as a recipe writes one: names, numbers, * / ( ) and powers of at most two digits — pint
#: evaluates what it parses, and ``9**9**9`` would run for hours
_UNIT_TEXT = re.compile(r"\s*[A-Za-z_°µΩ%0-9.\s*/()+-]*\s*")
_BIG_POWER = re.compile(r"(\*\*|\^)\s*\(?\s*[+-]?\s*(\d{3,}|\d+\s*(\*\*|\^))")


def _checked_unit(unit: str, where: str) -> None:
    if len(unit) > 64 or not _UNIT_TEXT.fullmatch(unit.replace("**", "*").replace("^", "*")) \
            or _BIG_POWER.search(unit):
        raise ConfigError(f"{where}: unit {brief(unit)} is not a unit a log is written in; write it as e.g. m/s, "
                          "rad/s, A, mA, V, W, s (powers of at most two digits)")


def unit_scale(unit: str, target: str, where: str) -> float:
    """Factor from ``unit`` to ``target`` (pint), or a one-line error naming ``where``."""
    import pint

    _checked_unit(unit, where)
    ureg = _registry()
    try:
        return float((1.0 * ureg(unit)).to(target).magnitude)
    except pint.errors.DimensionalityError as err:
        raise ConfigError(f"{where}: unit {brief(unit)} is not a {target} quantity; give one convertible to {target}") from err
    except Exception as err:         # pint's parser raises several kinds for text it cannot read
        raise ConfigError(f"{where}: unit {brief(unit)} does not parse; write it as e.g. m/s, rad/s, A, V, W, s") from err


def _indicator(feature: str, folder: str) -> str:
    """The name of a one-hot column: the feature, then the folder in lower case, any character
    that is not a letter, digit or _ written as _ (SANDY-LOAM -> terrain_sandy_loam)."""
    return f"{feature}_" + re.sub(r"\W", "_", folder.lower())


@dataclass(frozen=True)
class Signal:
    """One role's source in a log: which columns, combined how, scaled to the role's unit."""

    kind: str                          # one of _KINDS
    columns: tuple[str, ...] = ()      # products: pairs flattened (u0, i0, u1, i1, ...)
    scale: float = 1.0                 # the unit's factor times the recipe's scale
    offset: float = 0.0
    nominal: float | None = None
    categories: tuple[str, ...] = ()   # folder, labels: the folder or class names, numbered from 0
    lookup: tuple[str, str, str] = ("", "", "")   # lookup: (side table relative to the log, key column, value column)
    unit: str = ""
    linear: bool = False               # wheel speeds given in m/s of the tyre
    one_hot: bool = False              # folder: also a 0/1 column per folder (see _indicator)

    def describe(self) -> str:
        what = {"column": "{0}", "sum": "sum of {all}", "mean": "mean of {all}", "hypot": "hypot({all})",
                "products": "sum of products {pairs}", "nominal": "nominal {nominal}",
                "folder": "folder index in {cats}" + (" and a 0/1 column per folder" if self.one_hot else ""),
                "labels": "index of {0}'s name in {cats}" + (" and a 0/1 column per name" if self.one_hot else ""),
                "lookup": "{look[2]} of the row of {look[0]} whose {look[1]} is the file's name"}[self.kind]
        pairs = ", ".join(f"{a}*{b}" for a, b in zip(self.columns[::2], self.columns[1::2], strict=False))
        text = what.format(*self.columns[:1] or [""], all=", ".join(self.columns), pairs=pairs,
                           nominal=self.nominal, cats="/".join(self.categories), look=self.lookup)
        return text + (f" [{self.unit}]" if self.unit else "") + (f" x {self.scale:g}" if self.scale != 1 else "")


@dataclass(frozen=True)
class Keep:
    """The rows a recipe uses: ``column`` within [lo, hi], less ``trim_s`` at each end of a stretch."""

    column: str
    lo: float | None = None
    hi: float | None = None
    trim_s: float = 0.0

    def describe(self, trim: bool = True) -> str:
        lo, hi = ("" if b is None else f"{b:g}" for b in (self.lo, self.hi))
        return f"rows with {self.column} in [{lo or '-inf'}, {hi or 'inf'}]" + (
            f", less the first and last {self.trim_s:g} s of each stretch" if trim and self.trim_s else "")


@dataclass(frozen=True)
class Recipe:
    name: str
    source: str
    description: str = ""
    platform: str | None = None
    battery: dict[str, Any] = field(default_factory=dict)
    delimiter: str = "auto"            # auto, comma, whitespace, semicolon, tab
    comment: str | None = None
    header: bool = True
    names: tuple[str, ...] = ()        # header: false: the columns in order (extra ones ignored)
    time: Signal = field(default_factory=lambda: Signal("column", ("time",)))
    signals: dict[str, Signal] = field(default_factory=dict)
    features: dict[str, Signal] = field(default_factory=dict)
    wheels: bool = True                # false: no wheel columns in the table (a drone)
    keep: Keep | None = None           # rows outside are left out
    join: Join | None = None           # several files a run, joined by time (powerfit.ingest.join)

    def feature_columns(self) -> dict[str, tuple[str, int | None]]:
        """The table's extra columns: name -> (the feature, None for its value or the index of the
        folder whose 0/1 indicator it is)."""
        out: dict[str, tuple[str, int | None]] = {}
        for name, sig in self.features.items():
            out[name] = (name, None)
            if sig.one_hot:
                for k, cat in enumerate(sig.categories):
                    out[_indicator(name, cat)] = (name, k)
        return out

    def columns_used(self) -> set[str]:
        out = set(self.time.columns) | ({self.keep.column} if self.keep else set())
        for s in (*self.signals.values(), *self.features.values()):
            out.update(s.columns)
        return out

    def member_columns(self, name: str) -> set[str]:
        """The columns a joined recipe reads from its file ``name``: those it names ``name.COLUMN``,
        and the file's clock."""
        assert self.join is not None
        own = {c.split(".", 1)[1] for c in self.columns_used() - set(self.time.columns) if c.startswith(name + ".")}
        return own | {self.join.member(name).time or self.time.columns[0]}


def _signal(raw: Any, where: str, role: str | None) -> Signal:
    if isinstance(raw, str):
        raw = {"column": raw}
    if not isinstance(raw, dict):
        raise ConfigError(f"{where}: a signal is a mapping such as {{column: NAME, unit: m/s}}")
    kinds = [k for k in _KINDS if k in raw]
    if len(kinds) != 1:
        raise ConfigError(f"{where}: give exactly one of {', '.join(_KINDS)} (got {', '.join(kinds) or 'none'})")
    if "one_hot" in raw and not (("folder" in raw or "labels" in raw) and role is None):
        raise ConfigError(f"{where}.one_hot: only a folder or labels feature takes it (features.NAME: {{folder: [A, B], "
                          "one_hot: true}})")
    if ("classes" in raw or "labels" in raw) and role is not None:
        raise ConfigError(f"{where}: only a feature takes labels (features.NAME: {{labels: COLUMN, classes: [A, B], "
                          "one_hot: true}})")
    if ("classes" in raw) != ("labels" in raw):
        raise ConfigError(f"{where}: labels (a column of names) and classes (the names, numbered from 0) go together")
    known = {*_KINDS, "unit", "scale", "offset", "one_hot", "classes"}
    extra = sorted(str(k) for k in raw if k not in known)
    if extra:
        raise ConfigError(f"{where}: unknown key {brief(extra[0])}; a signal takes {', '.join(sorted(known))}")
    kind = kinds[0]
    value = raw[kind]
    unit = str(raw.get("unit", ""))
    scale, offset = raw.get("scale", 1.0), raw.get("offset", 0.0)
    for key, v in (("scale", scale), ("offset", offset)):
        if not (finite_number(v) and abs(v) <= MAX_FACTOR):
            raise ConfigError(f"{where}.{key} {brief(v)}: must be a number within ±{MAX_FACTOR:g}")
    if scale == 0:
        raise ConfigError(f"{where}.scale 0: would make the signal zero; give the factor (-1 flips its sign)")
    linear = False
    target = ROLE_UNITS.get(role or "")
    factor = 1.0
    if unit and target:
        if role in ("wheel_left", "wheel_right") and _dimension(unit) == _dimension(_WHEEL_LINEAR):
            factor, linear = unit_scale(unit, _WHEEL_LINEAR, where), True
        else:
            factor = unit_scale(unit, target, where)
    elif unit:
        _dimension(unit, where)                       # a feature's unit: it must at least parse
    if not (finite_number(factor) and 1 / MAX_FACTOR <= abs(factor) <= MAX_FACTOR):
        raise ConfigError(f"{where}: unit {brief(unit)} is {factor:.3g} of {target}; a log's unit is within a factor "
                          f"{MAX_FACTOR:g} of it (write the unit the column is in, e.g. mA, km/h)")
    if kind == "nominal":
        top = MAX_NOMINAL_VOLTAGE_V if role == "voltage" else MAX_FACTOR
        if not (finite_number(value) and 0 < value * factor * scale <= top):
            raise ConfigError(f"{where}.nominal {brief(value)}: must be a positive number up to {top:g}"
                              + (" V (no battery-powered robot's pack is higher)" if role == "voltage" else ""))
        return Signal(kind, (), 1.0, 0.0, float(value) * factor * float(scale), unit=unit)
    if kind == "folder":
        if not (isinstance(value, list) and value and all(isinstance(c, str) for c in value)):
            raise ConfigError(f"{where}.folder: a list of folder names, numbered from 0")
        one_hot = raw.get("one_hot", False)
        if not isinstance(one_hot, bool):
            raise ConfigError(f"{where}.one_hot {brief(one_hot)}: true or false (true: also a 0/1 column per folder)")
        return Signal(kind, (), 1.0, 0.0, categories=tuple(value), one_hot=one_hot)
    if kind == "labels":
        classes = raw["classes"]
        if not (isinstance(value, str) and value and isinstance(classes, list) and classes
                and all(isinstance(c, str) and c for c in classes) and len(set(classes)) == len(classes)):
            raise ConfigError(f"{where}: labels: COLUMN (of names) and classes: [NAME, ...] (distinct, numbered from 0)")
        one_hot = raw.get("one_hot", False)
        if not isinstance(one_hot, bool):
            raise ConfigError(f"{where}.one_hot {brief(one_hot)}: true or false (true: also a 0/1 column per name)")
        return Signal(kind, (value,), 1.0, 0.0, categories=tuple(classes), one_hot=one_hot)
    if kind == "lookup":
        if not (isinstance(value, dict) and set(value) == {"file", "key", "value"}
                and all(isinstance(v, str) and v for v in value.values())):
            raise ConfigError(f"{where}.lookup: {{file: SIDE_TABLE.csv, key: COLUMN, value: COLUMN}} (the file "
                              "relative to the log's folder; the key column holds the logs' file names)")
        return Signal(kind, (), float(scale), float(offset), unit=unit,
                      lookup=(value["file"], value["key"], value["value"]))
    if kind == "column":
        cols: tuple[str, ...] = (str(value),)
    elif kind == "products":
        if not (isinstance(value, list) and value and all(isinstance(p, list) and len(p) == 2 for p in value)):
            raise ConfigError(f"{where}.products: a list of [voltage column, current column] pairs")
        cols = tuple(str(c) for p in value for c in p)
    else:
        if not (isinstance(value, list) and len(value) >= 1):
            raise ConfigError(f"{where}.{kind}: a list of column names")
        cols = tuple(str(c) for c in value)
    return Signal(kind, cols, factor * float(scale), float(offset), unit=unit, linear=linear)


def _dimension(unit: str, where: str = "") -> Any:
    _checked_unit(unit, where or "recipe")
    ureg = _registry()
    try:
        return ureg(unit).dimensionality
    except Exception as err:
        raise ConfigError(f"{where or 'recipe'}: unit {brief(unit)} does not parse; write it as e.g. m/s, rad/s, A, V, W") from err


_DELIMITERS = {"auto": None, "comma": ",", ",": ",", "whitespace": r"\s+", "semicolon": ";", ";": ";",
               "tab": "\t", "\t": "\t"}


def _keep(raw: Any, source: str) -> Keep | None:
    if raw is None:
        return None
    if not (isinstance(raw, dict) and "column" in raw and set(raw) <= {"column", "min", "max", "trim_s"}
            and any(k in raw for k in ("min", "max"))
            and all(finite_number(raw.get(k, 0.0)) for k in ("min", "max", "trim_s"))):
        raise ConfigError(f"{source}: keep is {{column: NAME, min: LOW, max: HIGH, trim_s: SECONDS}} with finite "
                          "numbers and at least one of min and max (rows outside are left out; trim_s, optional, "
                          "also leaves out each stretch's first and last seconds)")
    trim = float(raw.get("trim_s", 0.0))
    if not 0.0 <= trim < 3600.0:
        raise ConfigError(f"{source}: keep.trim_s {trim:g}: give the seconds to leave out at each end, "
                          "from 0 to under an hour")
    lo, hi = raw.get("min"), raw.get("max")
    if lo is not None and hi is not None and lo > hi:
        raise ConfigError(f"{source}: keep.min {lo:g} is above keep.max {hi:g}; swap them")
    return Keep(str(raw["column"]), None if lo is None else float(lo), None if hi is None else float(hi), trim)


def recipe_from_dict(raw: Any, source: str) -> Recipe:
    if not isinstance(raw, dict):
        raise ConfigError(f"{source}: a recipe is a mapping with file, time, signals (and features)")
    known = {"name", "description", "platform", "battery", "file", "time", "signals", "features", "wheels", "keep",
             "join"}
    extra = sorted(str(k) for k in raw if k not in known)
    if extra:
        hint = difflib.get_close_matches(extra[0], known, n=1)
        raise ConfigError(f"{source}: unknown key {brief(extra[0])}" + (f"; did you mean {hint[0]!r}?" if hint else
                                                                     f"; a recipe takes {', '.join(sorted(known))}"))
    f = raw.get("file") or {}
    if not isinstance(f, dict):
        raise ConfigError(f"{source}: 'file' is a mapping (delimiter, comment, header, names)")
    delim = str(f.get("delimiter", "auto"))
    if delim not in _DELIMITERS:
        raise ConfigError(f"{source}: file.delimiter {brief(delim)}: choose auto, comma, whitespace, semicolon, tab")
    header = f.get("header", True)
    names = f.get("names", [])
    if not isinstance(header, bool) or not isinstance(names, list):
        raise ConfigError(f"{source}: file.header is true or false, file.names a list of column names")
    if not header and not names:
        raise ConfigError(f"{source}: file.header is false, so file.names must list the columns in order")
    if len({str(n) for n in names}) < len(names):
        twice = next(str(n) for n in names if [str(m) for m in names].count(str(n)) > 1)
        raise ConfigError(f"{source}: file.names lists {brief(twice)} twice; each column once")
    sig_raw = raw.get("signals") or {}
    if not isinstance(sig_raw, dict):
        raise ConfigError(f"{source}: 'signals' maps roles ({', '.join(r for r in ROLE_UNITS if r != 'time')}) "
                          "to columns")
    signals = {}
    for role, spec in sig_raw.items():
        if role not in ROLE_UNITS or role == "time":
            hint = difflib.get_close_matches(str(role), list(ROLE_UNITS), n=1)
            raise ConfigError(f"{source}: signals.{role} is not a role" + (f"; did you mean {hint[0]!r}?" if hint else
                              f"; roles: {', '.join(r for r in ROLE_UNITS if r != 'time')}"))
        signals[str(role)] = _signal(spec, f"{source}: signals.{role}", str(role))
    feat_raw = raw.get("features") or {}
    if not isinstance(feat_raw, dict):
        raise ConfigError(f"{source}: 'features' maps new column names to signals")
    features = {str(k): _signal(v, f"{source}: features.{k}", None) for k, v in feat_raw.items()}
    for name in features:
        if not name.isidentifier():
            raise ConfigError(f"{source}: features.{name}: a feature's name must be an identifier (letters, digits, _)")
    owner = {c.name: "the table's own column" for c in C.COLUMNS} | {"run": "the table's own column"}
    for name, sig in features.items():
        for column in (name, *(_indicator(name, cat) for cat in (sig.categories if sig.one_hot else ()))):
            if column in owner:
                raise ConfigError(f"{source}: features.{name}: the column {column} would clash with {owner[column]}; "
                                  "rename the feature" + (" or the folder" if column != name else ""))
            owner[column] = f"features.{name}"
    battery = raw.get("battery") or {}
    if not isinstance(battery, dict):
        raise ConfigError(f"{source}: 'battery' is a mapping of the robot description's battery keys")
    if raw.get("platform") is not None and not isinstance(raw["platform"], str):
        raise ConfigError(f"{source}: platform {brief(raw['platform'])}: a bundled platform's name or a robot YAML "
                          "file's path")
    if f.get("comment") is not None and not (isinstance(f["comment"], str) and len(f["comment"]) == 1):
        raise ConfigError(f"{source}: file.comment {brief(f['comment'])}: the one character that starts a comment "
                          "line, e.g. '%' or '#'")
    time_sig = _signal(raw.get("time", {"column": "time", "unit": "s"}), f"{source}: time", "time")
    if time_sig.kind not in ("column", "sum"):       # a clock is read (seconds + nanoseconds: a sum), not made up
        raise ConfigError(f"{source}: time: {time_sig.kind} is not a clock; give the column of the log's time, "
                          "e.g. time: {column: stamp, unit: s}")
    keep = _keep(raw.get("keep"), source)
    join = join_from_dict(raw.get("join"), source)
    r = Recipe(name=str(raw.get("name", Path(source).stem)), source=source, description=str(raw.get("description", "")),
               platform=raw.get("platform"), battery=battery, delimiter=delim,
               comment=f.get("comment"), header=header, names=tuple(str(n) for n in names), time=time_sig,
               signals=signals, features=features, wheels=bool(raw.get("wheels", True)), keep=keep,
               join=join)
    _check_complete(r)
    if join is not None:
        _check_joined(r, join)
    return r


def _check_joined(r: Recipe, join: Join) -> None:
    """A joined recipe names each column as FILE.COLUMN, and reads one clock column per file."""
    if r.time.kind != "column":
        raise ConfigError(f"{r.source}: time: a joined recipe reads each file's clock from one column "
                          "(time: {column: NAME, unit: s}; a file's own: join.files.NAME.time)")
    names = {m.name for m in join.members}
    for column in sorted(r.columns_used() - set(r.time.columns)):
        owner = column.split(".", 1)[0] if "." in column else None
        if owner not in names:
            raise ConfigError(f"{r.source}: column {brief(column)}: a joined recipe names a column with its file, "
                              f"FILE.COLUMN (files: {', '.join(sorted(names))})")


def _check_complete(r: Recipe) -> None:
    s = r.signals
    motion = ("v" in s and "omega" in s) or ("wheel_left" in s and "wheel_right" in s)
    power = "power" in s or "current" in s
    if not motion:
        raise ConfigError(f"{r.source}: the recipe gives no motion: map v and omega, or wheel_left and wheel_right")
    if not power:
        raise ConfigError(f"{r.source}: the recipe gives no power signal: map power (or products of motor V and I), "
                          "or current (with voltage, or a nominal voltage)")
    if "current" in s and "power" not in s and "voltage" not in s:
        raise ConfigError(f"{r.source}: current without voltage: map voltage, or give voltage: {{nominal: VOLTS}}")


def _recipes_dir() -> Any:
    return resources.files("powerfit").joinpath("data", "recipes")


def bundled_recipes() -> tuple[str, ...]:
    return tuple(sorted(p.name[:-5] for p in _recipes_dir().iterdir() if p.name.endswith(".yaml")))


def load_recipe(recipe: str | Path) -> Recipe:
    """A bundled recipe by name, or a recipe YAML file."""
    text = str(recipe)
    if text in bundled_recipes():
        source, body = f"{text}.yaml", _recipes_dir().joinpath(f"{text}.yaml").read_text(encoding="utf-8")
    else:
        path = Path(recipe)
        if not (path.suffix.lower() in (".yaml", ".yml") and path.is_file()):
            hint = difflib.get_close_matches(text, bundled_recipes(), n=1)
            raise ConfigError(f"--recipe {brief(text)}: no such recipe file or bundled recipe; " +
                              (f"did you mean {hint[0]!r}?" if hint else f"bundled: {', '.join(bundled_recipes())}"))
        if path.stat().st_size > _MAX_BYTES:
            raise ConfigError(f"{path}: {path.stat().st_size} bytes is not a recipe")
        source, body = str(path), read_text(path)
    try:
        raw = load_yaml(body, source)
    except yaml.YAMLError as err:
        raise ConfigError(f"{source}: not valid YAML ({str(err).splitlines()[0]})") from err
    return recipe_from_dict(raw, source)


def delimiter_regex(r: Recipe) -> str | None:
    return _DELIMITERS[r.delimiter]
