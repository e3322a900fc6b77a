"""One error tree for the whole package.

Every error a user can cause derives from :class:`PowerfitError`; the CLI catches it and
prints its message as a single line on stderr (exit code 1). Messages name the file, the
offending value and the way out.
"""

from __future__ import annotations

from typing import Any

__all__ = [
    "ConfigError",
    "ControlError",
    "ExportError",
    "ExpressionError",
    "FitError",
    "FormatError",
    "IngestError",
    "NavRefused",
    "OutputExistsError",
    "OutputWarning",
    "PlanningError",
    "PowerfitError",
    "RobotError",
    "RoleError",
    "SimulationError",
    "ToolchainError",
]


class PowerfitError(Exception):
    """Base of every error powerfit raises on bad input or a failed run.

    The message is kept to one line whatever it quotes: control characters taken from a user's
    file (a key named ``"\\n"``) are shown escaped, as ``repr`` would show them.
    """

    def __init__(self, *args: object) -> None:
        if args and isinstance(args[0], str):
            args = (_one_line(args[0]), *args[1:])
        super().__init__(*args)


def _one_line(text: str) -> str:
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


class ConfigError(PowerfitError, ValueError):
    """A parameter file or a setting is invalid (robot YAML, world YAML, CLI option)."""


class OutputExistsError(PowerfitError, FileExistsError):
    """An output path exists and ``--force`` was not given."""


class IngestError(PowerfitError):
    """A log cannot be turned into a training table."""


class FormatError(IngestError, ValueError):
    """A file is not in a format powerfit reads, or is corrupt or truncated."""


class RoleError(IngestError, LookupError):
    """A required signal (battery, odometry, current, ...) is missing from the logs."""


class SimulationError(PowerfitError):
    """The simulator was asked for something it cannot do."""


class FitError(PowerfitError):
    """A power model cannot be fitted or loaded."""


class ExportError(PowerfitError):
    """A model cannot be exported (unsafe, malformed, unknown target)."""


class PlanningError(PowerfitError):
    """No reference path could be planned."""


class NavRefused(PlanningError):
    """A goal refused before the robot moved: no path (start or goal off the map or in an
    obstacle, free space that does not connect them) or, with ``--reserve``, beyond the battery.
    It carries what a run folder of the refusal holds (its summary, the map, the parameters), so
    the refusal is kept like a run; it pickles (a navigation on a Dask worker)."""

    def __init__(self, message: str, summary: dict[str, Any] | None = None, plot_args: dict[str, Any] | None = None,
                 params: Any = None) -> None:
        super().__init__(message, summary, plot_args, params)
        self.summary, self.plot_args, self.params = summary or {}, plot_args or {}, params

    def __str__(self) -> str:
        return str(self.args[0])


class ControlError(PowerfitError):
    """The controller could not be built or run."""


class RobotError(PowerfitError):
    """A robot (simulated or over ROS) failed or is unreachable."""


class ExpressionError(PowerfitError, ValueError):
    """Text that is not an allowed expression."""


class ToolchainError(PowerfitError):
    """A build tool the command needs (the C compiler) is missing or failed."""


class OutputWarning(UserWarning):
    """Something about the user's files they must hear even when the command fails (an output
    that could not be put back, and where it was kept)."""
