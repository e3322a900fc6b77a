"""The range of each number a user sets, stated once, beside the setting.

A settings dataclass declares a field as ``dt_s: float = bounded(1.8, 0.01, 10.0, "s")``; its
``__post_init__`` calls :func:`check_bounds`, so that a parameter file, a script and a command-line
option meet the same check and the same one line (``--recover-after -1`` and ``stall_s: -1`` in a
parameter file are refused alike: the option looks its range up with :func:`bound_of`). A range
is physical — what any robot's loop, sensor or solver can use — not a taste: a value inside it
drives, perhaps badly; one outside it cannot (a zero acceleration limit divides by zero, a 1 ns
period never ends, zero scans in a row "lost" is lost at once).
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Any

from powerfit.core.errors import ConfigError
from powerfit.core.numbers import brief, finite_number

__all__ = ["Bound", "bound_of", "bounded", "check_bounds"]


@dataclass(frozen=True, slots=True)
class Bound:
    """``lo`` .. ``hi`` (either end open: excluded), in ``unit``; ``whole``: a whole number;
    ``nullable``: None (off, or derived) is taken too."""

    lo: float
    hi: float
    unit: str = ""
    lo_open: bool = False
    hi_open: bool = False
    whole: bool = False
    nullable: bool = False

    def describe(self) -> str:
        """What the value must be, e.g. "a number in (0, 10] s" or "a whole number in 1 .. 1000"."""
        unit = f" {self.unit}" if self.unit else ""
        if self.whole:
            text = f"a whole number in {self.lo:g} .. {self.hi:g}{unit}"
        else:
            text = f"a number in {'(' if self.lo_open else '['}{self.lo:g}, {self.hi:g}{')' if self.hi_open else ']'}{unit}"
        return text + (", or null" if self.nullable else "")

    def holds(self, value: Any) -> bool:
        if value is None:
            return self.nullable
        if not finite_number(value) or (self.whole and not isinstance(value, int)):
            return False
        above = value > self.lo if self.lo_open else value >= self.lo
        below = value < self.hi if self.hi_open else value <= self.hi
        return bool(above and below)

    def check(self, value: Any, where: str) -> Any:
        """``value``, or a :class:`ConfigError` naming ``where`` (a key or an option) and the range."""
        if not self.holds(value):
            raise ConfigError(f"{where} {brief(value)}: must be {self.describe()}")
        return value


def bounded(default: Any, lo: float, hi: float, unit: str = "", **kw: Any) -> Any:
    """A dataclass field with a range (see :class:`Bound`): ``x: float = bounded(0.2, 0, 1, "m")``."""
    return field(default=default, metadata={"bound": Bound(lo, hi, unit, **kw)})


def bound_of(cls: type, name: str) -> Bound:
    """The range a settings class states for its field ``name``."""
    for f in fields(cls):
        if f.name == name and "bound" in f.metadata:
            return f.metadata["bound"]  # type: ignore[no-any-return]
    raise KeyError(f"{cls.__name__}.{name} states no range")


def check_bounds(obj: Any) -> None:
    """Every bounded field of the dataclass ``obj`` within its range (the first that is not: a
    :class:`ConfigError` naming it)."""
    for f in fields(obj):
        if (b := f.metadata.get("bound")) is not None:
            b.check(getattr(obj, f.name), f.name)
