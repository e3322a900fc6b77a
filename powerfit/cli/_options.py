"""Option parsing every command shares: points, poses, lists, numbers, the ``--platform`` option."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import typer

from powerfit.core.errors import ConfigError
from powerfit.core.maps import MAX_COORDINATE_M
from powerfit.core.robot import DEFAULT_PLATFORM

__all__ = ["PLATFORM_HELP", "finite", "int_list", "old_name", "platform_option", "point", "pose", "positive", "renamed"]

PLATFORM_HELP = (f"Robot description: a bundled platform name (default {DEFAULT_PLATFORM}) or a robot "
                 "YAML file (geometry, limits, battery, sensors, firmware).")




def _floats(text: str, option: str, n: int, example: str, count: str | None = None) -> tuple[float, ...]:
    count = count or str(n)
    try:
        vals = tuple(float(v) for v in text.split(","))
    except ValueError as err:
        raise ConfigError(f"{option} {text!r}: expected {count} comma-separated numbers, e.g. {option} {example}") from err
    if len(vals) != n or not all(math.isfinite(v) for v in vals):
        raise ConfigError(f"{option} {text!r}: expected {count} finite comma-separated numbers, e.g. {option} {example}")
    if any(abs(v) > MAX_COORDINATE_M for v in vals):
        raise ConfigError(f"{option} {text!r}: beyond ±{MAX_COORDINATE_M:g} (metres or radians); no map is that large")
    return vals


def point(text: str, option: str) -> tuple[float, float]:
    """``X,Y`` in metres."""
    x, y = _floats(text, option, 2, "1.8,1.8")
    return x, y


def pose(text: str, option: str) -> tuple[float, float, float]:
    """``X,Y[,TH]`` in metres and radians; without TH the robot faces +x (heading 0). A heading
    beyond ±2π is refused: it reads as degrees given for radians."""
    n = 2 if text.count(",") == 1 else 3
    vals = _floats(text, option, n, "0,0,0", "2 or 3")
    th = vals[2] if n == 3 else 0.0
    if abs(th) > 2 * math.pi:
        raise ConfigError(f"{option} {text!r}: heading {th:g} is in radians (|TH| <= 2π); for {th:g}° pass "
                          f"{vals[0]:g},{vals[1]:g},{math.radians(th):.4f}")
    return vals[0], vals[1], th


def int_list(text: str, option: str, allowed: range) -> tuple[int, ...]:
    try:
        vals = tuple(int(v) for v in text.split(","))
    except ValueError as err:
        raise ConfigError(f"{option} {text!r}: expected a comma-separated list of whole numbers, "
                          f"e.g. {option} {allowed.start},{allowed.start + 1}") from err
    bad = [v for v in vals if v not in allowed]
    if bad:
        raise ConfigError(f"{option} {text!r}: {bad[0]} is outside {allowed.start}..{allowed.stop - 1}")
    return vals


def positive(value: float, option: str, unit: str = "") -> float:
    """A finite number > 0."""
    if not (math.isfinite(value) and value > 0):
        raise ConfigError(f"{option} {value}: must be a finite number > 0{' ' + unit if unit else ''}")
    return value


def robot_limit(value: float | None, option: str, key: str, unit: str) -> float | None:
    """A speed or turn-rate limit given on the command line, in the range a robot file's ``key``
    meets (one set of checks: a 1e-300 m/s top speed would plan a path of 1e300 steps)."""
    from powerfit.core.robot_ranges import RANGES

    if value is None:
        return None
    lo, hi = RANGES[key]
    if not (math.isfinite(value) and lo <= value <= hi):
        raise ConfigError(f"{option} {value:g}: must be {lo:g} to {hi:g} {unit}, as a robot's limits are")
    return value


def finite(value: float, option: str) -> float:
    if not math.isfinite(value):
        raise ConfigError(f"{option} {value}: must be a finite number")
    return value


def files(*values: Path | str | None) -> list[Path]:
    """The values that name existing files or folders (inputs an output must not replace): a
    ``--platform`` or ``--world`` given as a file, a model, a parameter file, and the image a map
    YAML names."""
    from powerfit.core.maps import map_image

    found = [Path(v) for v in values if v is not None and str(v) and Path(v).exists()]
    return found + [img for f in found if (img := map_image(f)) is not None]


def platform_option() -> Any:
    """The ``--platform NAME|FILE.yaml`` option (its value goes to :func:`load_platform`)."""
    return typer.Option(DEFAULT_PLATFORM, "--platform", help=PLATFORM_HELP)


def old_name(option: str) -> Any:
    """A renamed option's old spelling, kept hidden for one release so that scripts still run."""
    return typer.Option(None, option, hidden=True)


def renamed(new: Any, old: Any, new_name: str, old_name: str, default: Any) -> Any:
    """The value of an option renamed so that one name means one thing in every command: the new
    spelling's, else the old one's (a warning says the new name once the command succeeds), else
    ``default``. Both given is one line."""
    import warnings

    if old is not None and new is not None:
        raise ConfigError(f"{old_name} and {new_name} are one option ({old_name} is its old name): give {new_name}")
    if old is not None:
        warnings.warn(f"{old_name} is now {new_name} here (the old name goes in the next release)", FutureWarning,
                      stacklevel=2)
        return old
    return default if new is None else new
