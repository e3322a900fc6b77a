"""Numbers read from files (YAML, JSON): what counts as one.

YAML and JSON integers have no size limit, and ``math.isfinite`` raises ``OverflowError`` on one
a float cannot hold; ``True`` is an ``int`` to Python. Every loader asks :func:`finite_number`,
and names a refused value by :func:`brief`, so that its one-line error stays one short line.
"""

from __future__ import annotations

import math
import numbers
from typing import Any

__all__ = ["MEASURED_DIGITS", "brief", "finite_number", "measured"]


def finite_number(v: Any) -> bool:
    """Whether ``v`` is a real number (not a bool; numpy's scalars count) that a float holds finitely."""
    if isinstance(v, bool) or not isinstance(v, numbers.Real):
        return False
    try:
        return math.isfinite(v)
    except OverflowError:
        return False


def brief(v: Any, limit: int = 40) -> str:
    """``repr(v)``, cut to about ``limit`` characters with the whole length said."""
    text = repr(v)
    return text if len(text) <= limit else f"{text[:limit // 2]}… ({len(text)} characters)"


#: significant digits a measurement is written to (a float's noise, 36.199999999999974 s, is in the 16th)
MEASURED_DIGITS = 10


def measured(o: Any) -> Any:
    """``o`` (a summary: dicts, lists, numbers, text) with every float rounded to
    :data:`MEASURED_DIGITS` significant digits, as a run's summary.json is written."""
    if isinstance(o, float):
        return float(f"{o:.{MEASURED_DIGITS}g}") if math.isfinite(o) else o
    if isinstance(o, dict):
        return {k: measured(v) for k, v in o.items()}
    if isinstance(o, list | tuple):
        return [measured(v) for v in o]
    return o
