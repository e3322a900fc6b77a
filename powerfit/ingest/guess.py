"""A recipe guessed from an unknown tabular log's columns, for the user to check and edit.

``powerfit inspect LOG`` prints it when a log is not a ROS log or topic export. The guess reads
the first rows: the delimiter and comment character, whether the first row is a header (or, in
a headerless log, a legend in its comment lines, as a REGBOT's ``%  7  8 Motor current left,
right [A]``), and then each column's role from its name *and* its values:

* names are split into words (``curL`` → cur, l; ``field.twist.twist.linear.x`` → twist, linear,
  x; ``input_voltage``), so that the spellings of common exports are known: ROS CSV exports,
  VESC Tool logs (``ms_today``, ``input_voltage``, ``current_in``, ``current_motor``,
  ``amp_hours``), short names (``vx``, ``wz``, ``cI``, ``VI``);
* a current is one of four kinds — the pack's input current, a motor's phase current, a side's
  driver current, or a charge counter — and columns of different kinds are never summed: the
  pack's input current is taken alone, per-side currents are summed, a motor's phase current is
  used only paired with that motor's voltage, a counter never;
* a voltage column is the pack's when its words say so (battery, bus, input) or its values are
  a steady pack voltage; a guessed nominal voltage is never written where a voltage column
  exists, and without one it comes from ``--platform``'s pack, else the recipe asks for it;
* the values confirm or doubt each name: a clock must run forward, a pack voltage be steady and
  positive, a counter climb, a speed stay within the robot's limits (``--platform``).

Each role's line says how sure the guess is: ``sure`` (name and values agree), ``likely`` (the
name alone, or the values alone), ``guess`` (by position); units come from the legend or the
names (``_mps``, ``[A]``, ``ms_``) and the time's unit from its magnitude.
"""

from __future__ import annotations

import dataclasses
import json
import re
import textwrap
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from powerfit.core.robot import RobotDescription
from powerfit.ingest._csv import epoch_unit_scale
from powerfit.ingest.checks import TIME_UNITS_S

__all__ = ["Role", "guess_joined_recipe", "guess_recipe"]

_HEAD_LINES = 2000
_WIDTH = 76

_TIME = {"time", "stamp", "timestamp", "secs", "sec", "epoch", "t", "timems", "nsecs"}
_POWER = {"power", "watts", "watt", "pw", "p"}
_VOLT = {"voltage", "volt", "volts", "vbat", "vbatt", "vin", "vbus", "vi", "vsys", "vcc"}
_CURRENT = {"current", "cur", "curr", "amp", "amps", "ampere", "i", "ci", "iin", "ibat", "ibus", "ibatt"}
_COUNTER = {"hours", "hour", "ah", "mah", "wh", "charge", "charged", "consumed", "used", "drawn", "coulomb",
            "coulombs", "tachometer", "energy"}
_PACK = {"bat", "batt", "battery", "bus", "in", "input", "supply", "total", "pack", "main", "sys", "ci", "iin",
         "ibat", "ibus", "ibatt", "vbat", "vbatt", "vin", "vbus", "vi", "vsys"}
_PHASE = {"motor", "phase", "d", "q", "axis", "iq", "id", "mot", "winding"}
_LEFT, _RIGHT = {"l", "left"}, {"r", "right"}
_SPEED = {"vel", "velocity", "speed", "wheel", "spd"}
_V_NAMES = {"v", "vx", "vel", "velocity", "speed", "linvel", "vmps", "v_mps", "forward"}
_OMEGA_NAMES = {"w", "wz", "omega", "yawrate", "gz", "omegaz", "yaw_rate", "gyro_z", "omega_radps", "w_z"}
_UNIT_WORDS = {"sec": "s", "secs": "s", "s": "s", "ms": "ms", "msec": "ms", "us": "us", "ns": "ns", "a": "A",
               "ma": "mA", "v": "V", "mv": "mV", "w": "W", "m/s": "m/s", "mps": "m/s", "rad/s": "rad/s",
               "radps": "rad/s", "rad": "rad", "m": "m", "deg": "deg", "rpm": "rpm", "deg/s": "deg/s"}


@dataclass(frozen=True, slots=True)
class Role:
    """What the guess found for one role: its recipe signal (YAML flow text), how sure, and why."""

    role: str
    signal: str
    sure: str          # "sure", "likely" or "guess"
    why: str
    columns: tuple[str, ...] = ()


@dataclass(frozen=True, slots=True)
class _Column:
    name: str
    words: tuple[str, ...]
    values: np.ndarray
    unit: str | None          # from a legend or the name

    @property
    def word_set(self) -> set[str]:
        return set(self.words)

    def has(self, words: set[str]) -> bool:
        return bool(self.word_set & words)

    @property
    def side(self) -> str | None:
        if self.has(_LEFT):
            return "left"
        if self.has(_RIGHT):
            return "right"
        number = next((w for w in reversed(self.words) if w.isdigit()), None)
        return number

    @property
    def finite(self) -> np.ndarray:
        return self.values[np.isfinite(self.values)]


def _words(name: str) -> tuple[str, ...]:
    text = re.sub(r"^%?field\.", "", name.strip())
    text = re.sub(r"\[[^\]]*\]", "", text)                       # a unit in brackets is no word
    text = re.sub(r"([a-z0-9])([A-Z])", r"\1_\2", text)          # curL -> cur_L, velL -> vel_L, cI -> c_I
    text = re.sub(r"([a-zA-Z])(\d)", r"\1_\2", text)              # current1 -> current_1
    return tuple(w for w in re.split(r"[^a-z0-9]+", text.lower()) if w)


def _unit_in(name: str) -> str | None:
    bracket = re.search(r"\[([^\]]+)\]|\(([^)]+)\)", name)
    if bracket:
        return _UNIT_WORDS.get((bracket.group(1) or bracket.group(2)).strip().lower())
    tail = re.search(r"_(mps|radps|ms|ns|us|ma|mv|a|v|w|s)$", name.lower())
    return _UNIT_WORDS.get(tail.group(1)) if tail else None


def _number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _layout(lines: list[str]) -> tuple[str, str | None, list[str], list[list[str]]]:
    """Delimiter, comment marker, the comment lines and the data rows (split)."""
    def noted(line: str, mark: str | None) -> bool:       # rostopic -p's header "%time,field..." is no comment
        return bool(mark) and line.lstrip().startswith(mark) and not line.lstrip().startswith("%time")  # type: ignore[arg-type]

    comment = next((c for c in ("%", "#", "//") if any(noted(ln, c) for ln in lines)), None)
    notes = [ln for ln in lines if noted(ln, comment)]
    data = [ln for ln in lines if ln.strip() and not noted(ln, comment)]
    first = data[0] if data else ""
    delim = "comma" if "," in first else "semicolon" if ";" in first else "tab" if "\t" in first else "whitespace"
    sep = {"comma": ",", "semicolon": ";", "tab": "\t"}.get(delim)
    rows = [ln.split(sep) if sep else ln.split() for ln in data]
    return delim, comment, notes, [[c.strip().strip('"') for c in r] for r in rows]


_LEGEND = re.compile(r"^\W*((?:\d+\s+)+)(.+)$")


def _legend(notes: list[str], count: int) -> dict[int, tuple[str, str | None]]:
    """Column names and units from comment lines that number the columns (``%  7  8 Motor current
    left, right [A]: 0.03 0.05``; ``%  1    time 0.003 sec``): index (0-based) -> (name, unit)."""
    out: dict[int, tuple[str, str | None]] = {}
    for line in notes:
        m = _LEGEND.match(line.strip())
        if not m:
            continue
        idx = [int(i) - 1 for i in m.group(1).split()]
        text = m.group(2).split(":")[0] if ":" in m.group(2) else re.sub(r"(\s+[-+\d.eE]+)+(\s+\w+)?\s*$", "", m.group(2))
        unit_m = re.search(r"\[([^\]]+)\]", m.group(2))
        if not unit_m and ":" not in m.group(2):
            tail = re.search(r"[-+\d.eE]+\s+(\w+)\s*$", m.group(2))
            unit_m = tail
        units = [u.strip() for u in unit_m.group(1).split(",")] if unit_m else []
        text = re.sub(r"\[[^\]]*\]|\([^)]*\)", " ", text).strip()
        parts = [p.strip() for p in text.split(",")]
        if len(idx) > 1 and len(parts) == len(idx):         # "Motor current left, right" / "Pose x,y,h,tilt"
            head = parts[0].rsplit(" ", 1)
            base, parts[0] = (head[0], head[1]) if len(head) == 2 else ("", head[0])
            names = [f"{base} {p}" for p in parts]
        elif len(idx) == 1:
            names = [text]
        else:
            continue
        for k, (i, n) in enumerate(zip(idx, names, strict=True)):
            if 0 <= i < count and n:
                unit = units[k] if k < len(units) else (units[0] if units else None)
                out[i] = ("_".join(_words(n)) or f"col{i + 1}", _UNIT_WORDS.get((unit or "").lower()))
    return out


def _columns(names: Sequence[str], rows: list[list[str]], units: dict[str, str | None]) -> list[_Column]:
    cols = []
    for k, name in enumerate(names):
        vals = np.array([float(r[k]) if k < len(r) and _number(r[k]) else np.nan for r in rows], float)
        cols.append(_Column(name, _words(name), vals, units.get(name) or _unit_in(name)))
    return cols


def _steady_pack(c: _Column, robot: RobotDescription | None) -> tuple[bool, str]:
    v = c.finite
    if v.size == 0:
        return False, "no numbers"
    mean, spread = float(np.mean(v)), float(np.std(v))
    if not mean > 0:
        return False, f"mean {mean:.3g} V"
    steady = spread <= 0.15 * mean
    if robot is not None:
        lo, hi = 0.7 * robot.battery.cutoff_v, 1.3 * float(robot.battery.ocv(1.0))
        fits = lo <= mean <= hi
        return steady and fits, (f"mean {mean:.3g} V, {'steady' if steady else 'varying'}"
                                 + ("" if fits else f"; {robot.name}'s pack is {lo:.3g}-{hi:.3g} V"))
    return steady and 1.0 <= mean <= 1000.0, f"mean {mean:.3g} V, {'steady' if steady else 'varying'}"


def _climbs(c: _Column) -> bool:
    v = c.finite
    d = np.diff(v)
    return v.size > 10 and np.ptp(v) > 0 and float(np.mean(d >= 0)) > 0.99 and float(np.mean(d > 0)) > 0.2


def _current_kind(c: _Column) -> str:
    if c.has(_COUNTER):
        return "counter"
    if c.has(_PHASE):
        return "phase"
    if c.has(_PACK):
        return "input"
    if c.side is not None:
        return "side"
    return "plain"


def _is_current(c: _Column) -> bool:
    return c.has(_CURRENT) and not c.has({"voltage", "volt"} | _POWER - {"p"}) and c.words != ("i", "d")


def _is_voltage(c: _Column) -> bool:
    return (c.has(_VOLT) or (c.has({"v", "u"}) and c.has(_PACK)) or c.unit in ("V", "mV")) and not c.has(_CURRENT)


def _time_unit(c: _Column) -> tuple[str, str]:
    if c.unit in ("s", "ms", "us", "ns"):
        return c.unit, f"unit {c.unit} from its name"
    if c.has({"ms", "msec"}):
        return "ms", "milliseconds by its name"
    if c.has({"ns", "nsec", "nsecs"}):
        return "ns", "nanoseconds by its name"
    _, unit = epoch_unit_scale(c.values)     # as the CSV reader tells an epoch clock's unit
    return (unit, f"epoch {unit} by its magnitude") if unit != "s" else ("s", "seconds")


def _sure(name_says: bool, values_say: bool) -> str:
    return "sure" if name_says and values_say else "likely" if name_says or values_say else "guess"


def _q(name: str) -> str:
    """A column name as YAML reads it back: plain where it can be, else quoted."""
    return name if re.fullmatch(r"[A-Za-z_][A-Za-z0-9_.\-]*", name) else json.dumps(name)


def _flow(columns: Sequence[str], kind: str = "column", unit: str | None = None) -> str:
    body = f"{kind}: {_q(columns[0])}" if kind == "column" else f"{kind}: [{', '.join(map(_q, columns))}]"
    return "{" + body + (f", unit: {unit}" if unit else "") + "}"


def _time_role(cols: Sequence[_Column]) -> Role | None:
    """The clock: a time-like name, confirmed by a clock running forward; else the first column that
    runs forward."""
    timed = next((c for c in cols if c.has(_TIME) or c.words[:2] == ("ms", "today")), None)
    forward = next((c for c in cols if c.finite.size > 1 and np.all(np.diff(c.finite) >= 0)), None)
    tcol = timed or forward or (cols[0] if cols else None)
    if tcol is None:
        return None
    unit, why = _time_unit(tcol)
    runs = tcol.finite.size > 1 and bool(np.all(np.diff(tcol.finite) >= 0))
    return Role("time", _flow([tcol.name], unit=unit), _sure(tcol is timed, runs),
                f"{'a time name' if tcol is timed else 'the first column'}"
                f"{', running forward' if runs else ', NOT running forward'}; {why}", (tcol.name,))


def _signal_roles(cols: Sequence[_Column], robot: RobotDescription | None) -> list[Role]:
    """The roles other than the clock found among ``cols``, in recipe order."""
    out: list[Role] = []
    used: set[str] = set()

    def take(role: Role) -> None:
        out.append(role)
        used.update(role.columns)

    v_max = robot.limits.v_max_mps if robot else 50.0
    w_max = robot.limits.omega_max_radps if robot else 50.0

    def within(c: _Column, top: float, what: str) -> tuple[bool, str]:
        peak = float(np.max(np.abs(c.finite))) if c.finite.size else 0.0
        ok = peak <= 1.2 * top
        return ok, f"peak {peak:.3g} {what}" + ("" if ok else f", beyond {1.2 * top:.3g} (1.2x the limit): check the unit")

    free = [c for c in cols if c.name not in used]
    # body speeds
    vcol = next((c for c in free if ("linear" in c.words and "x" in c.words and not c.has({"acceleration", "accel"}))
                 or "".join(c.words) in _V_NAMES or "_".join(c.words) in _V_NAMES
                 or (c.has({"velocity", "vel"}) and c.words[-1] == "x" and not c.has({"angular", "wheel"}))), None)
    wcol = next((c for c in free if ("angular" in c.words and "z" in c.words) or "".join(c.words) in _OMEGA_NAMES
                 or "_".join(c.words) in _OMEGA_NAMES), None)
    if vcol is not None and wcol is not None:
        ok, why = within(vcol, v_max, "m/s")
        take(Role("v", _flow([vcol.name], unit=vcol.unit or "m/s"), _sure(True, ok), why, (vcol.name,)))
        ok, why = within(wcol, w_max, "rad/s")
        take(Role("omega", _flow([wcol.name], unit=wcol.unit or "rad/s"), _sure(True, ok), why, (wcol.name,)))
    # wheel speeds: a speed word and a side
    wheels = [c for c in cols if c.name not in used and c.has(_SPEED) and c.side in ("left", "right")
              and not _is_voltage(c) and not _is_current(c)]
    left = next((c for c in wheels if c.side == "left"), None)
    right = next((c for c in wheels if c.side == "right"), None)
    if left is not None and right is not None:
        for role, c in (("wheel_left", left), ("wheel_right", right)):
            ok, why = within(c, v_max, "m/s")
            take(Role(role, _flow([c.name], unit=c.unit or "m/s"), _sure(True, ok),
                      f"{why} (m/s at the tyre, or rad/s: check)", (c.name,)))
    # power: a power column, else currents by kind (never summing kinds), with the pack voltage
    volts = [c for c in cols if c.name not in used and _is_voltage(c)]
    packs = [c for c in volts if c.has(_PACK) or not (c.has(_PHASE) or c.side is not None)]
    power = next((c for c in cols if c.name not in used and c.has(_POWER) and not c.has(_COUNTER) and not _is_current(c)
                  and not _is_voltage(c)), None)
    currents = [c for c in cols if c.name not in used and _is_current(c)]
    kinds = {c.name: _current_kind(c) for c in currents}
    counters = [c.name for c in currents if kinds[c.name] == "counter" or _climbs(c)]
    currents = [c for c in currents if c.name not in counters]
    pack_v = None
    if packs:
        judged = [(c, *_steady_pack(c, robot)) for c in packs]
        best = next((j for j in judged if j[1] and j[0].has(_PACK)), None) or next((j for j in judged if j[1]), None) \
            or judged[0]
        pack_v = best[0]
    if power is not None:
        mean = float(np.mean(power.finite)) if power.finite.size else float("nan")
        take(Role("power", _flow([power.name], unit=power.unit or "W"), _sure(True, bool(mean > 0)),
                  f"a power column, mean {mean:.3g} W", (power.name,)))
    else:
        inputs = [c for c in currents if kinds[c.name] == "input"]
        sides = [c for c in currents if kinds[c.name] == "side"]
        phases = [c for c in currents if kinds[c.name] == "phase"]
        plain = [c for c in currents if kinds[c.name] == "plain"]
        motor_v = {c.side: c for c in volts if c not in packs and c.side is not None}
        paired = [(motor_v[c.side], c) for c in phases if c.side in motor_v]
        unit = next((c.unit for c in currents if c.unit), None) or "A"
        if inputs:
            c = next((c for c in inputs if c.has({"in", "input", "ci", "iin"})), inputs[0])
            take(Role("current", _flow([c.name], unit=c.unit or "A"), "sure",
                      f"the pack's input current{_others(currents, c)}", (c.name,)))
        elif len(paired) >= 2:
            pairs = ", ".join(f"[{_q(v.name)}, {_q(i.name)}]" for v, i in paired)
            take(Role("power", "{products: [" + pairs + "], unit: W}", "likely",
                      "each motor's voltage times its current (the power at the motors)",
                      tuple(n for v, i in paired for n in (v.name, i.name))))
        elif len({c.side for c in sides}) >= 2:
            take(Role("current", _flow([c.name for c in sides], "sum", unit), "likely",
                      "each side's driver current, summed (one kind: nothing else added)", tuple(c.name for c in sides)))
        elif len(plain) == 1 or (not plain and phases):
            c = plain[0] if plain else phases[0]
            take(Role("current", _flow([c.name], unit=c.unit or "A"), "guess" if c in phases else "likely",
                      "a motor's phase current, not the pack's: check" if c in phases else "the one current column",
                      (c.name,)))
        elif plain:
            c = plain[0]
            take(Role("current", _flow([c.name], unit=c.unit or "A"), "guess",
                      f"the first of {len(plain)} currents of unknown kind ({', '.join(x.name for x in plain)}): "
                      "pick the pack's", (c.name,)))
        if counters:
            out.append(Role("counters", "", "sure", f"charge or energy counters, not currents: {', '.join(counters)}",
                            tuple(counters)))
            used.update(counters)
    if pack_v is not None:
        ok, why = _steady_pack(pack_v, robot)
        take(Role("voltage", _flow([pack_v.name], unit=pack_v.unit or "V"), _sure(pack_v.has(_PACK) or pack_v.has(_VOLT), ok),
                  f"the pack's voltage: {why}", (pack_v.name,)))
    elif robot is not None:
        out.append(Role("voltage", f"{{nominal: {robot.battery.nominal_v:.4g}, unit: V}}", "likely",
                        f"no voltage column: the nominal voltage of {robot.name}'s pack (--platform)"))
    else:
        out.append(Role("voltage", "", "guess", "no voltage column: give the pack's nominal voltage "
                        "(voltage: {nominal: V, unit: V}) or run inspect with --platform ROBOT"))
    return out


def _others(currents: Sequence[_Column], chosen: _Column) -> str:
    rest = [c.name for c in currents if c is not chosen]
    return f" (alone: {', '.join(rest)} are other kinds)" if rest else ""


@dataclass(frozen=True, slots=True)
class _Table:
    """A tabular log's head as the guess reads it."""

    delim: str
    comment: str | None
    header: bool
    names: list[str]
    legend: bool
    columns: list[_Column]


def _read_head(path: Path) -> _Table | None:
    with path.open("r", encoding="utf-8", errors="replace") as f:
        lines = [ln.rstrip("\n") for _, ln in zip(range(_HEAD_LINES), f, strict=False)]
    delim, comment, notes, rows = _layout(lines)
    if not rows:
        return None
    header = not all(_number(c) for c in rows[0] if c)
    width = len([c for c in rows[0] if c])
    legend = {} if header else _legend(notes, width)
    names = [c for c in rows[0] if c] if header else [legend.get(i, (f"col{i + 1}", None))[0] for i in range(width)]
    units = {legend[i][0]: legend[i][1] for i in legend}
    return _Table(delim, comment, header, names, bool(legend), _columns(names, rows[1:] if header else rows, units))


def _head_lines(what: str, stem: str, platform: str | None, t: _Table) -> list[str]:
    out = [f"# A recipe guessed from {what}: check every line, fill in what is",
           "# missing, save it, then: powerfit ingest LOGS --recipe FILE.yaml",
           "#   -o table.parquet" + ("" if platform else " --platform ROBOT.yaml"),
           f"name: {stem if stem[:1].isalpha() else 'my_log'}"]
    if platform:
        out.append(f"platform: {platform}")
    out += ["file:", f"  delimiter: {t.delim}"]
    if t.comment:
        out.append(f"  comment: \"{t.comment}\"")
    out.append(f"  header: {'true' if t.header else 'false'}")
    if not t.header:
        out.append("  # the columns in order" + (" (from the log's legend)" if t.legend else ": rename them"))
        out += textwrap.wrap(f"names: [{', '.join(map(_q, t.names))}]", _WIDTH, initial_indent="  ",
                             subsequent_indent="         ")
    return out


def _signal_lines(roles: list[Role], names: Sequence[str]) -> list[str]:
    by_role = {r.role: r for r in roles}
    out = ["signals:"]
    if "v" not in by_role and "wheel_left" not in by_role:
        out += ["  # motion: v and omega, or wheel_left and wheel_right",
                "  # v: {column: NAME, unit: m/s}", "  # omega: {column: NAME, unit: rad/s}"]
    for r in roles:
        out += _commented(f"{r.role} ({r.sure}): {r.why}", "  ")
        if r.role == "current":
            out += _commented("taken discharge positive: add scale: -1 if the log's is not", "  ")
        if r.signal:            # a long flow mapping continues on indented lines, as YAML allows
            out += textwrap.wrap(f"  {r.role}: {r.signal}", _WIDTH + 2, subsequent_indent="      ",
                                 break_on_hyphens=False, break_long_words=False)
        elif r.role == "voltage":
            out.append("  # voltage: {nominal: V, unit: V}")
    if not any(r.role in ("current", "power") for r in roles):
        out += ["  # current: {column: NAME, unit: A}   (or power: {column: NAME, unit: W})"]
    taken = {c for r in roles for c in r.columns}
    rest = [n for n in names if n not in taken]
    if rest:
        out += ["# features (pass columns through, e.g. climb: {column: C, unit: m/s}):",
                *textwrap.wrap(", ".join(rest), _WIDTH, initial_indent="#   ", subsequent_indent="#   ")]
    return out


def guess_recipe(path: Path, robot: RobotDescription | None = None, platform: str | None = None) -> str:
    """A commented recipe YAML for ``path`` (see the module docstring); ``robot`` (named
    ``platform`` in the recipe) checks the values against its pack and limits."""
    t = _read_head(path)
    if t is None:
        return f"# {path}: no data rows to guess a recipe from\n"
    time = _time_role(t.columns)
    roles = _signal_roles([c for c in t.columns if time is None or c.name not in time.columns], robot)
    out = _head_lines(path.name, re.sub(r"[^A-Za-z0-9_]", "_", path.stem), platform, t)
    if time is not None:
        out += [*_commented(f"time ({time.sure}): {time.why}", ""), f"time: {time.signal}"]
    return "\n".join(out + _signal_lines(roles, [n for n in t.names if time is None or n not in time.columns])) + "\n"


def guess_joined_recipe(folder: Path, files: Sequence[Path], robot: RobotDescription | None = None,
                        platform: str | None = None) -> str:
    """A commented recipe YAML that joins ``files`` (one run's, in ``folder``) by time: each file a
    member named for its stem, each member's clock found in it, the roles found across every
    file's columns (``FILE.COLUMN``), the base the file that carries the power."""
    heads = {p: h for p in files if (h := _read_head(p)) is not None}
    if len(heads) < 2:
        return f"# {folder}: fewer than two tables with data rows to join\n"
    members: dict[str, tuple[Path, Role | None, _Table]] = {}
    for p, h in heads.items():
        name = re.sub(r"\W", "_", p.stem) or "file"
        name = name if name[:1].isalpha() else f"f_{name}"
        while name in members:
            name += "_"
        members[name] = (p, _time_role(h.columns), h)
    cols = [dataclasses.replace(c, name=f"{m}.{c.name}") for m, (_, t, h) in members.items() for c in h.columns
            if t is None or c.name not in t.columns]
    roles = _signal_roles(cols, robot)
    power = next((r for r in roles if r.role in ("power", "current")), None)
    base = power.columns[0].split(".", 1)[0] if power else next(iter(members))
    clocks = {m: t.columns[0] if t else h.names[0] for m, (_, t, h) in members.items()}
    clock = clocks[base]
    steps = [float(np.median(np.diff(c.finite))) for m, (_, t, h) in members.items() for c in h.columns
             if c.name == clocks[m] and c.finite.size > 2]
    scale = _time_unit(next(c for c in members[base][2].columns if c.name == clock))
    tolerance = float(f"{1.5 * max(steps) * dict(TIME_UNITS_S).get(scale[0], 1.0):.2g}") if steps else 0.1
    out = _head_lines(f"the {len(members)} files of {folder.name}", re.sub(r"[^A-Za-z0-9_]", "_", folder.name),
                      platform, members[base][2])
    time = members[base][1]
    out += [*_commented(f"time ({time.sure if time else 'guess'}): each file's clock, {scale[1]}", ""),
            f"time: {_flow([clock], unit=scale[0])}", "join:", "  files:"]
    for m, (p, _t, _h) in members.items():
        out.append(f"    {m}: " + (_q(p.name) if clocks[m] == clock else f"{{pattern: {_q(p.name)}, time: {_q(clocks[m])}}}"))
    out += [f"  base: {base}", "  method: interpolate",
            *_commented(f"one and a half times the slowest file's step: {tolerance:g} s", "  "),
            f"  tolerance_s: {tolerance:g}"]
    names = [c.name for c in cols]
    return "\n".join(out + _signal_lines(roles, names)) + "\n"


def _commented(text: str, indent: str) -> list[str]:
    return textwrap.wrap(text, _WIDTH, initial_indent=f"{indent}# ", subsequent_indent=f"{indent}#   ")
