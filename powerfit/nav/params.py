"""Navigation parameters as a YAML file, as Nav2 users keep them: ``powerfit nav --params FILE``.

One file holds the three parts of a drive a user tunes — the NMPC (``controller``:
:class:`~powerfit.nav.nmpc.NMPCSettings`), the loop around it (``navigation``:
:class:`~powerfit.nav.run.NavSettings`: tolerances, recoveries, the collision monitor) and the
scan matcher (``localization``: :class:`~powerfit.nav.localize.LocalizerSettings`) — on top of
a named profile. The bundled profiles are such files (``powerfit/data/params/*.yaml``), generated
from the code's own defaults by ``python -m powerfit.nav.params`` so that they never drift; a
user copies one and edits it. Every key is checked: an unknown name, a wrong type or a
non-finite number is refused in one line naming the file, the key and what it takes.

A ROS 2 parameter file is taken as well, as a Nav2 user keeps one for each node:
``powerfit_nav: {ros__parameters: {...}}`` (or ``/**``), its settings nested by section or
written as dotted names (``controller.w_power: 0.002``), as ``ros2 param dump`` writes them.
"""

from __future__ import annotations

import dataclasses
import difflib
import inspect
import re
from dataclasses import dataclass, field, fields, replace
from enum import StrEnum
from importlib import resources
from pathlib import Path
from typing import Any

from powerfit.core.bounds import bound_of
from powerfit.core.errors import ConfigError
from powerfit.core.numbers import brief, finite_number
from powerfit.core.robot import RobotDescription
from powerfit.core.yamlio import load_yaml, read_text
from powerfit.nav.localize import LocalizerSettings
from powerfit.nav.nmpc import PROFILES, Mode, NMPCSettings, Profile, Shooting, Solver
from powerfit.nav.run import NavSettings
from powerfit.nav.shooting import WITHDRAWN

__all__ = ["NAVIGATION", "SECTIONS", "NavOverrides", "NavParams", "bundled_params_text", "dump_params", "for_platform",
           "load_params", "resolve_params"]

#: YAML section -> the settings class it fills.
SECTIONS: dict[str, type] = {"controller": NMPCSettings, "navigation": NavSettings, "localization": LocalizerSettings}
_MAX_BYTES = 1 << 20
#: each profile's navigation rules. The thesis profile keeps the thesis's local goal, the path
#: point 29 ahead, even where the chord to it crosses a wall's inflated corner, so chapter 4
#: reproduces (pulling it back into sight changes four of the five configurations' runs: config 1
#: 34.4 s -> 44.7 s and a stall recovery); the fast profile pulls it back until the chord clears the map.
NAVIGATION: dict[Profile, NavSettings] = {Profile.thesis: NavSettings(line_of_sight=False),
                                          Profile.fast: NavSettings()}


@dataclass(frozen=True)
class NavParams:
    """A named profile with the user's changes: what one drive runs with."""

    profile: Profile = Profile.thesis
    controller: NMPCSettings = field(default_factory=lambda: PROFILES[Profile.thesis])
    navigation: NavSettings = field(default_factory=lambda: NAVIGATION[Profile.thesis])
    localization: LocalizerSettings = field(default_factory=LocalizerSettings)
    source: str = "the thesis profile"      # where they came from, for the run's summary

    @classmethod
    def of(cls, profile: Profile | str) -> NavParams:
        p = Profile(profile)
        return cls(p, PROFILES[p], NAVIGATION[p], LocalizerSettings(), f"the {p.value} profile")


#: the settings' named choices, by their annotation's text: a YAML value is one of their names
ENUMS: dict[str, type[StrEnum]] = {"Mode": Mode, "Solver": Solver, "Shooting": Shooting}


def _kind(annotation: str) -> str:
    """The YAML value a dataclass field takes, from its annotation's text."""
    if annotation in ENUMS:
        return annotation
    for kind in ("tuple", "bool", "int", "float", "str"):
        if re.search(rf"\b{kind}\b", annotation):
            return kind
    raise TypeError(f"no YAML kind for {annotation!r}")            # a field added without a kind here


#: The largest whole number a setting takes (each counts steps, points or iterations); the
#: dataclasses check their own, tighter ranges.
MAX_COUNT = 1_000_000


def _value(raw: Any, f: dataclasses.Field[Any], where: str) -> Any:
    annotation = str(f.type)
    if raw is None:
        if "None" in annotation:
            return None
        raise ConfigError(f"{where}: null is not allowed here; give a value or remove the key")
    kind = _kind(annotation)
    if kind in ENUMS:
        choices = [c.value for c in ENUMS[kind]]
        if not isinstance(raw, str):
            raise ConfigError(f"{where} {brief(raw)}: must be text, one of {', '.join(choices)}")
        if raw in WITHDRAWN:
            return raw                          # the settings refuse it, saying why it was withdrawn
        if raw not in choices:
            near = difflib.get_close_matches(raw, choices, n=1)
            hint = f"did you mean {near[0]}? " if near else ""
            raise ConfigError(f"{where} {brief(raw)}: {hint}choose {', '.join(choices)}")
        return ENUMS[kind](raw)
    if kind == "bool":
        if not isinstance(raw, bool):
            raise ConfigError(f"{where} {brief(raw)}: must be true or false")
        return raw
    if kind == "str":
        if not isinstance(raw, str):
            raise ConfigError(f"{where} {brief(raw)}: must be text")
        return raw
    if kind == "tuple":
        if not (isinstance(raw, list) and all(isinstance(v, int) and not isinstance(v, bool) for v in raw)):
            raise ConfigError(f"{where} {brief(raw)}: must be a list of whole numbers, e.g. [3, 5]")
        return tuple(raw)
    if isinstance(raw, bool) or not isinstance(raw, int | float):
        raise ConfigError(f"{where} {brief(raw)}: must be a number")
    if kind == "int":
        if not (isinstance(raw, int) or (finite_number(raw) and float(raw).is_integer())):
            raise ConfigError(f"{where} {brief(raw)}: must be a whole number")
        if not 0 <= raw <= MAX_COUNT:         # (counts of steps, points, iterations: each costs time)
            raise ConfigError(f"{where} {brief(raw)}: must be a whole number in 0 .. {MAX_COUNT}")
        return int(raw)
    if not finite_number(raw):
        raise ConfigError(f"{where} {brief(raw)}: must be a finite number")
    return float(raw)


def _section(base: Any, raw: Any, source: str, name: str) -> Any:
    if raw is None:
        return base
    if not isinstance(raw, dict):
        raise ConfigError(f"{source}: '{name}' must be a mapping of settings (key: value)")
    known = {f.name: f for f in fields(base)}
    changes = {}
    for key, value in raw.items():
        if key not in known:
            near = difflib.get_close_matches(str(key), list(known), n=1)
            hint = f"did you mean {name}.{near[0]}?" if near else f"{name} takes {', '.join(known)}"
            raise ConfigError(f"{source}: {name}.{key} is not a setting; {hint}")
        changes[key] = _value(value, known[key], f"{source}: {name}.{key}")
    try:
        return replace(base, **changes)
    except ConfigError as err:
        raise ConfigError(f"{source}: {name}: {err}") from err


def load_params(source: str | Path | None, *, profile: Profile | str | None = None,
                platform: RobotDescription | None = None) -> NavParams:
    """Parameters from a YAML file (any subset of its keys) over a profile: ``profile``, else
    the file's ``profile`` key, else thesis, made the ``platform``'s (:func:`for_platform`) when
    one is given. ``source`` None: the profile as bundled."""
    import yaml

    if source is None:
        base = NavParams.of(profile or Profile.thesis)
        return for_platform(base, platform) if platform is not None else base
    path = Path(source)
    if not path.is_file():
        raise ConfigError(f"{path}: no such parameter file; start from a bundled one (`powerfit params copy "
                          "fast`) or pass none")
    if path.stat().st_size > _MAX_BYTES:
        raise ConfigError(f"{path}: {path.stat().st_size} bytes is not a parameter file (at most {_MAX_BYTES})")
    try:
        doc = load_yaml(read_text(path), str(path))
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        at = f" at line {mark.line + 1}" if mark is not None else ""
        raise ConfigError(f"{path}: not valid YAML{at}; check its indentation and colons") from err
    doc = {} if doc is None else doc
    if not isinstance(doc, dict):
        raise ConfigError(f"{path}: a parameter file is a mapping with profile, {', '.join(SECTIONS)}")
    doc = _from_ros2_form(doc, path)
    unknown = sorted(str(k) for k in doc if k not in ("profile", *SECTIONS))
    if unknown:
        raise ConfigError(f"{path}: {unknown[0]} is not a section; the file takes profile, {', '.join(SECTIONS)}")
    name = profile or doc.get("profile") or Profile.thesis         # the command line's --profile wins
    try:
        base = NavParams.of(name)
    except ValueError as err:
        raise ConfigError(f"{path}: profile {brief(name)}: choose {', '.join(Profile)}") from err
    if platform is not None:
        base = for_platform(base, platform)
    parts = {key: _section(getattr(base, key), doc.get(key), str(path), key) for key in SECTIONS}
    return NavParams(base.profile, **parts, source=f"{path} over {base.source}")


#: the node names a ROS 2 parameter file may give powerfit's settings under, in order of preference
ROS2_NODE_NAMES = ("powerfit_nav", "/powerfit_nav", "/**")


def _from_ros2_form(doc: dict[Any, Any], path: Path) -> dict[Any, Any]:
    """A ROS 2 parameter file's settings for powerfit's node, as powerfit's own form; any other
    document as it is."""
    nodes = {k: v for k, v in doc.items() if isinstance(v, dict) and "ros__parameters" in v}
    if not nodes:
        return doc
    if len(nodes) != len(doc):
        other = next(str(k) for k in doc if k not in nodes)
        raise ConfigError(f"{path}: {other} has no ros__parameters; a ROS 2 parameter file gives each node's "
                          "settings as NODE: {ros__parameters: {...}}")
    name = next((n for n in ROS2_NODE_NAMES if n in nodes), None)
    if name is None:
        if len(nodes) > 1:
            raise ConfigError(f"{path}: parameters for the nodes {', '.join(map(str, nodes))}; give powerfit's "
                              f"under {ROS2_NODE_NAMES[0]} (or /**)")
        name = next(iter(nodes))
    flat = nodes[name]["ros__parameters"]
    if not isinstance(flat, dict):
        raise ConfigError(f"{path}: {name}.ros__parameters must be a mapping of settings")
    out: dict[Any, Any] = {}
    for key, value in flat.items():
        if key == "use_sim_time":          # every ROS 2 node's parameter; powerfit follows /clock by itself
            continue
        section, dot, setting = str(key).partition(".")
        if not dot:
            out[key] = value
            continue
        part = out.setdefault(section, {})
        if not isinstance(part, dict):
            raise ConfigError(f"{path}: {key} and {section} both given; write the section's settings one way")
        part[setting] = value
    return out


@dataclass(frozen=True, slots=True)
class NavOverrides:
    """What a command line (or a script) says over a profile and a parameter file; None: not said."""

    profile: Profile | None = None
    mode: Mode | None = None
    solver: Solver | None = None
    shooting: Shooting | None = None
    jit: bool | None = None
    power_weight: float | None = None       # w_power (power mode) or w_energy (energy mode)
    time_limit_s: float | None = None
    stall_s: float | None = None            # 0: never recover
    monitor_margin_m: float | None = None   # negative: the collision monitor off
    learn_terrain: bool | None = None       # learn the terrain from the measured power (on a terrain map)

    def __post_init__(self) -> None:
        for name, enum in (("profile", Profile), ("mode", Mode), ("solver", Solver), ("shooting", Shooting)):
            value = getattr(self, name)
            if value is not None and value not in tuple(enum):
                near = difflib.get_close_matches(str(value), [e.value for e in enum], n=1)
                hint = f"did you mean {near[0]}? " if near else ""
                raise ConfigError(f"{name} {brief(value)}: {hint}choose {', '.join(enum)}")
            if value is not None:
                object.__setattr__(self, name, enum(value))
        # the ranges a parameter file's keys meet (one set of checks for the file and the options)
        for name, option, cls, key in (("power_weight", "--power-weight", NMPCSettings, "w_power"),
                                       ("stall_s", "--recover-after", NavSettings, "stall_s"),
                                       ("time_limit_s", "--time-limit", NavSettings, "time_limit_s")):
            if (value := getattr(self, name)) is not None:
                bound_of(cls, key).check(value, option)
        margin, top = self.monitor_margin_m, bound_of(NavSettings, "monitor_margin_m").hi
        if margin is not None and not (finite_number(margin) and margin <= top):      # (negative: off)
            raise ConfigError(f"--monitor-margin {brief(margin)}: must be a number of metres up to {top:g} "
                              "(negative: the monitor off)")


#: the robot the profiles are stated for: the TurtleBot3 Burger's radius (m)
REFERENCE_RADIUS_M = 0.105
#: the most a robot may move between two solves, in its own radii
MAX_RADII_A_PERIOD = 4.0
#: Nav2's default xy_goal_tolerance: the most a scaled success tolerance grows to (m)
MAX_SUCCESS_TOLERANCE_M = 0.25


def for_platform(p: NavParams, platform: RobotDescription) -> NavParams:
    """A profile as stated for the TurtleBot3 Burger, made the ``platform``'s. A faster robot
    drives at its own speed and turn-rate limits — as far as its control period allows: it moves
    at most ``MAX_RADII_A_PERIOD`` of its radii between solves (the thesis profile's Burger moves
    3.4, solving every 1.8 s) — with the acceleration in proportion within its wheels' limit, where
    that is over 1.1 times the profile's speed; a larger one (``k`` = radius /
    0.105 m > 1) also looks ahead, switches the field on, backs off and stops ``k`` times as far
    (the success tolerance at most Nav2's 0.25 m, the stop 0.15 m, well inside it), with the collision monitor's margin and the
    safety guard's ``k`` times the Burger's (at most 5 and 10 cm). The Burger itself, and a robot
    like it, keeps the profile as it is."""
    c, n, lim, geo = p.controller, p.navigation, platform.limits, platform.geometry
    k = max(1.0, geo.robot_radius_m / REFERENCE_RADIUS_M)
    period_s = c.control_period_s if c.control_period_s is not None else c.dt_s
    v_max = min(lim.v_max_mps, MAX_RADII_A_PERIOD * geo.robot_radius_m / period_s)
    speed = max(1.0, v_max / c.v_max_mps)
    if speed <= 1.1 and k <= 1.0:
        return p
    accel = min(c.accel_max_mps2 * speed, lim.wheel_accel_max_radps2 * geo.wheel_radius_m)
    ctrl = replace(c, v_max_mps=max(v_max, c.v_max_mps), v_min_mps=max(c.v_min_mps * speed, -lim.v_max_mps),
                   omega_max_radps=max(c.omega_max_radps, min(lim.omega_max_radps, c.omega_max_radps * speed)),
                   accel_max_mps2=accel)
    nav = n
    if k > 1.0:
        ctrl = replace(ctrl, clearance_margin_m=min(0.10, c.clearance_margin_m * k))
        nav = replace(n, lookahead_points=round(n.lookahead_points * k), activation_range_m=n.activation_range_m * k,
                      back_off_m=n.back_off_m * k,
                      goal_tolerance_m=min(MAX_SUCCESS_TOLERANCE_M * 0.6, n.goal_tolerance_m * k),
                      success_tolerance_m=min(MAX_SUCCESS_TOLERANCE_M, n.success_tolerance_m * k),
                      monitor_margin_m=None if n.monitor_margin_m is None else min(0.05, n.monitor_margin_m * k))
    return replace(p, controller=ctrl, navigation=nav, source=f"{p.source} scaled to the {platform.name}")


def resolve_params(source: NavParams | Path | str | None = None, overrides: NavOverrides | None = None, *,
                   platform: RobotDescription | None = None) -> NavParams:
    """The one resolution of what a drive runs with: a named profile, or a parameter file over
    its profile, or parameters already built (``source``); then the ``overrides``; then the
    controller's speed limits within the ``platform``'s. A profile (by name, or under a file) is
    first made the platform's (:func:`for_platform`); parameters already built are taken as they
    are. The CLI, :class:`powerfit.mission.NavRequest` and the experiments all call this; nothing
    downstream applies an override again."""
    o = overrides if overrides is not None else NavOverrides()
    if isinstance(source, NavParams):
        base = source if o.profile is None or o.profile is source.profile else \
            replace(NavParams.of(o.profile), navigation=source.navigation, localization=source.localization)
    elif source is None or (isinstance(source, str) and source in tuple(Profile)):
        base = NavParams.of(o.profile or source or Profile.thesis)
        base = for_platform(base, platform) if platform is not None else base
    else:
        base = load_params(source, profile=o.profile, platform=platform)
    ctrl, nav = base.controller, base.navigation
    changes: dict[str, Any] = {k: v for k, v in (("mode", o.mode), ("solver", o.solver), ("transcription", o.shooting),
                                                 ("jit", o.jit)) if v is not None}
    if o.power_weight is not None:
        changes["w_energy" if changes.get("mode", ctrl.mode) is Mode.energy else "w_power"] = o.power_weight
    if platform is not None:                 # the profile's limits, within the robot's
        lim = platform.limits
        changes.update(v_max_mps=min(ctrl.v_max_mps, lim.v_max_mps), v_min_mps=max(ctrl.v_min_mps, -lim.v_max_mps),
                       omega_max_radps=min(ctrl.omega_max_radps, lim.omega_max_radps))
    loop: dict[str, Any] = {}
    if o.time_limit_s is not None:
        loop["time_limit_s"] = o.time_limit_s
    if o.stall_s is not None:
        loop["stall_s"] = o.stall_s
    if o.monitor_margin_m is not None:
        loop["monitor_margin_m"] = o.monitor_margin_m if o.monitor_margin_m >= 0 else None
    if o.learn_terrain is not None:
        loop["learn_terrain"] = o.learn_terrain
    nav = replace(nav, **loop)
    if not (finite_number(nav.time_limit_s) and nav.time_limit_s > 0):
        raise ConfigError(f"navigation.time_limit_s {brief(nav.time_limit_s)}: must be a finite number > 0 seconds")
    return replace(base, controller=replace(ctrl, **changes), navigation=nav)


def _comments(cls: type) -> dict[str, str]:
    """Each field's trailing comment in the class's source: the code's documentation, reused."""
    out = {}
    for line in inspect.getsource(cls).splitlines():
        m = re.match(r"\s+(\w+): [^=]+=.*?#\s*(.+)$", line)
        if m:
            out[m.group(1)] = m.group(2).strip()
    return out


def _yaml_value(v: Any) -> str:
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, tuple):
        return "[" + ", ".join(str(x) for x in v) + "]"
    if isinstance(v, str):
        return str(v.value) if isinstance(v, StrEnum) else v
    return repr(v)


def dump_params(params: NavParams) -> str:
    """The parameters as a commented YAML file that :func:`load_params` reads back exactly."""
    lines = [f"# powerfit nav parameters: {params.source}.",
             "# Copy this file, change what you need (any key may be left out), and drive with",
             "#   powerfit nav --params FILE ...",
             "# Units are in the names: _m metres, _s seconds, _mps m/s, _radps rad/s, _rad radians.",
             "# Options given on the command line (--mode, --solver, --time-limit, ...) override the file.",
             "", f"profile: {params.profile.value}"]
    for key, cls in SECTIONS.items():
        lines += ["", f"{key}:"]
        notes = _comments(cls)
        settings = getattr(params, key)
        for f in fields(settings):
            text = f"  {f.name}: {_yaml_value(getattr(settings, f.name))}"
            note = notes.get(f.name)
            lines.append(f"{text:<40}# {note}" if note else text)
    return "\n".join(lines) + "\n"


def bundled_params_text(profile: Profile | str) -> str:
    """The bundled parameter file of a profile, as shipped."""
    return (resources.files("powerfit") / "data" / "params" / f"{Profile(profile).value}.yaml").read_text(encoding="utf-8")


if __name__ == "__main__":                 # regenerate the bundled files: python -m powerfit.nav.params
    root = Path(__file__).resolve().parents[1] / "data" / "params"
    root.mkdir(exist_ok=True)
    for p in Profile:
        (root / f"{p.value}.yaml").write_text(dump_params(NavParams.of(p)), encoding="utf-8")
        print(root / f"{p.value}.yaml")
