"""Numbers read from files (YAML, JSON): what counts as one.

YAML and JSON integers have no size limit, and ``math.isfinite`` raises ``OverflowError`` on one
a float cannot hold; ``True`` is an ``int`` to Python. Every loader asks :func:`finite_number`,
and names a refused value by :func:`brief`, so that its one-line error stays one short line.
"""

from __future__ import annotations

import math
import numbers
from typing import Any

__all__ = ["brief", "finite_number"]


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
