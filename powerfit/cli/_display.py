"""Numbers and expressions for people: the terminal's width, constants to 4 significant digits.

Files keep full precision; only what is printed is shortened. An expression is shown through
SymPy (which also folds what it can: ``2*x + 3*x`` → ``5*x``) with every constant rounded to
``digits`` significant digits, and elided with "…" where the terminal is too narrow.
"""

from __future__ import annotations

import os
import shutil
import sys

__all__ = ["fit_width", "shown", "terminal_width"]


def terminal_width() -> int:
    """The terminal's columns (``COLUMNS`` when set, as shells and CI set it), at least 40; no
    limit when the output goes to a file or a pipe and no width is set (nothing to fit)."""
    if not os.environ.get("COLUMNS") and not sys.stdout.isatty():
        return 100_000
    return max(40, shutil.get_terminal_size((100, 24)).columns)


def fit_width(text: str, width: int) -> str:
    """``text`` cut to ``width`` characters, an ellipsis marking the cut."""
    return text if len(text) <= width else text[: max(1, width - 1)] + "…"


#: the narrowest column a wrapped text keeps beside its row; narrower, it goes below the row
MIN_WRAP_COLUMN = 30


def wrap_after(prefix: str, text: str, width: int) -> list[str]:
    """``prefix`` then the whole of ``text``, wrapped at spaces (or inside a long token) to
    ``width``: beside the prefix, continued under its own first character, or — where the prefix
    leaves less than :data:`MIN_WRAP_COLUMN` — on indented lines below it. Nothing is cut."""
    import textwrap

    def wrap(s: str, w: int) -> list[str]:
        return textwrap.wrap(s, max(8, w), break_on_hyphens=False, break_long_words=True) or [""]

    room = width - len(prefix)
    if room >= MIN_WRAP_COLUMN:
        parts = wrap(text, room)
        return [prefix + parts[0]] + [" " * len(prefix) + p for p in parts[1:]]
    return [fit_width(prefix.rstrip(), width)] + ["      " + p for p in wrap(text, width - 6)]


def shown(expression: str, inputs: list[str], digits: int = 4) -> str:
    """The expression as SymPy prints it, constants to ``digits`` significant digits; the text
    itself when it does not parse (it is printed, never evaluated)."""
    from powerfit.core.errors import ExpressionError
    from powerfit.model.expr import parse, to_sympy_rounded

    try:
        return str(to_sympy_rounded(parse(expression, inputs), digits)).replace("**", "^")
    except (ExpressionError, ValueError, TypeError, RecursionError):
        return expression


def physics_note(robot: object = None, platform: object = None) -> None:
    """Say once, on stderr, where a robot's power physics do not stand on its own data: ``robot`` a
    description, or ``platform`` a model's ``{name, sha256}`` (a bundled description it matches)."""
    from powerfit.core.robot import RobotDescription, bundled_platforms, load_platform

    if robot is None and isinstance(platform, dict) and platform.get("name") in bundled_platforms():
        bundled = load_platform(str(platform["name"]))
        robot = bundled if bundled.digest() == platform.get("sha256") else None
    if isinstance(robot, RobotDescription) and (note := robot.power_physics_note()):
        import textwrap

        print(textwrap.fill(note, terminal_width(), initial_indent="note: ", subsequent_indent="  "), file=sys.stderr)
