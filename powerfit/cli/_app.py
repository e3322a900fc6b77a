"""The ``powerfit`` app, its command groups, and what every command shares: one error path,
signals, progress bars.

Every command exits 0 on success, 1 on bad input or a failed run (one line on stderr that
names the file, the value and the fix), 2 on usage errors.
"""

from __future__ import annotations

import functools
import inspect
import os
import re
import signal
import sys
import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import TYPE_CHECKING, Any, TypeVar

import typer
from typer.core import TyperCommand, TyperGroup
from typer.models import OptionInfo

from powerfit.core.errors import OutputWarning, PowerfitError
from powerfit.core.version import __version__

if TYPE_CHECKING:
    from powerfit.core.signals import StopFlag

F = TypeVar("F", bound=Callable[..., Any])

#: The order ``powerfit --help`` lists the commands in: the pipeline's, left to right.
PIPELINE_ORDER = ("simulate", "inspect", "ingest", "fit", "show", "export", "map", "plan", "nav", "predict",
                  "experiment", "demo", "record", "platform", "world", "recipe", "params")

#: Help placeholders for text options, by parameter name (flags show none; choices their values).
PLACEHOLDERS = {
    "platform": "NAME|FILE", "world": "NAME|FILE", "source": "NAME|FILE", "typestore": "NAME|DIR",
    "start": "X,Y[,TH]", "goal": "X,Y", "target": "COLUMN", "features": "COLUMNS", "operators": "OPS",
    "current_topic": "TOPIC", "odom_topic": "TOPIC", "scan_topic": "TOPIC", "battery_topic": "TOPIC",
    "battery_voltage": "TOPIC.FIELD", "battery_current": "TOPIC.FIELD",
    "cmd_topic": "TOPIC", "scheduler": "ADDRESS", "configs": "LIST", "params": "FILE", "topic": "ROLE=TOPIC",
    "recipe": "NAME|FILE", "objective": "shortest|energy|time",
}


#: The panels a long command's ``--help`` groups its options in, by command and parameter name
#: (the rest stay under "Options": the output, --force, --help).
PANELS: dict[str, dict[str, tuple[str, ...]]] = {
    "nav": {"Map and goal": ("world", "start", "goal", "terrain", "objective", "planner"),
            "Robot and power model": ("platform", "model", "no_power", "allow_other_model", "reserve", "learn_terrain"),
            "Controller": ("params", "profile", "mode", "power_weight", "avoid", "solver", "shooting", "jit",
                           "localization", "time_limit", "recover_after", "monitor_margin", "seed"),
            "ROS": ("robot", "odom_topic", "scan_topic", "battery_topic", "battery_voltage", "battery_current", "cmd_topic", "twist_stamped", "wait",
                    "serve")},
    "ingest": {"Signals": ("platform", "recipe", "topic", "current_topic", "current_raw", "soc", "capacity",
                           "typestore", "recover"),
               "Grid and split": ("rate", "time", "max_gap", "split", "val_frac", "seed")},
    "fit": {"Search": ("target", "features", "operators", "engine", "time_limit", "max_complexity", "max_evaluations",
                       "threads", "seed", "normalize", "search_rows", "mirror", "baselines")},
    "plan": {"Planner": ("planner", "time", "iterations", "seed", "inflate", "spacing", "known_only"),
             "Robot and power model": ("platform", "objective", "model", "v_max", "omega_max")},
}
#: Terminals at least this wide get rich's boxed help; narrower ones, and pipes, click's plain
#: form, whose option names are never cut (rich's five columns cut them at 80 columns)
WIDE_HELP = 100


def _bare_help(option: Any) -> Any:
    if option is not None:
        option.metavar = ""           # `--help` is a flag: no `<bool>` beside it
    return option


def _wide_help() -> bool:
    import shutil

    return shutil.get_terminal_size((80, 24)).columns >= WIDE_HELP


class _Command(TyperCommand):
    def get_help_option(self, ctx: Any) -> Any:
        return _bare_help(super().get_help_option(ctx))

    def format_help(self, ctx: Any, formatter: Any) -> None:
        if _wide_help():
            return super().format_help(ctx, formatter)
        return super(TyperCommand, self).format_help(ctx, formatter)     # (click's, as typer vendors it)

    def format_options(self, ctx: Any, formatter: Any) -> None:
        """The plain form's options, one section per panel (:data:`PANELS`)."""
        panels: dict[str, list[tuple[str, str]]] = {}
        for param in self.get_params(ctx):
            if (record := param.get_help_record(ctx)) is not None:
                panels.setdefault(getattr(param, "rich_help_panel", None) or "Options", []).append(record)
        for name, rows in panels.items():
            with formatter.section(name):
                formatter.write_dl(rows)


class _PipelineGroup(TyperGroup):
    """Lists the commands in pipeline order (:data:`PIPELINE_ORDER`), unknown ones last."""

    def list_commands(self, ctx: Any) -> list[str]:
        rank = {name: i for i, name in enumerate(PIPELINE_ORDER)}
        return sorted(super().list_commands(ctx), key=lambda n: rank.get(n, len(rank)))

    def get_help_option(self, ctx: Any) -> Any:
        return _bare_help(super().get_help_option(ctx))

    def format_help(self, ctx: Any, formatter: Any) -> None:
        if _wide_help():
            return super().format_help(ctx, formatter)
        return super(TyperGroup, self).format_help(ctx, formatter)


app = typer.Typer(name="powerfit", add_completion=False, no_args_is_help=True, cls=_PipelineGroup,
                  pretty_exceptions_enable=False,
                  help="Data-driven power models and energy-aware NMPC for differential-drive robots.")
simulate_app = typer.Typer(no_args_is_help=True, cls=_PipelineGroup, help="The simulated TurtleBot3: drive it, write real logs.")
map_app = typer.Typer(no_args_is_help=True, cls=_PipelineGroup, help="Occupancy-grid maps (map_server YAML + PGM).")
app.add_typer(simulate_app, name="simulate")
app.add_typer(map_app, name="map")
experiment_app = typer.Typer(no_args_is_help=True, cls=_PipelineGroup, help="Reproduce the thesis's chapter-4 experiments, and beat them.")
app.add_typer(experiment_app, name="experiment")


#: set when a command has done its work: a signal after that (the process is only exiting) changes
#: nothing and is ignored, rather than turning a finished command into an exit code 130
_FINISHED = {"command": False}
#: signals that arrived before a command installed its own handlers (while importing, parsing)
_EARLY_SIGNALS: list[int] = []


#: the longest run of characters without a space an error line echoes whole (a path, a value)
MAX_ECHOED = 160
#: the longest error line
MAX_ERROR_LINE = 1000


def bounded_line(message: str) -> str:
    """``message`` with every over-long word (a 200,000-character value, a path of a thousand
    folders) cut in its middle, saying how long it was, and the line itself cut at
    :data:`MAX_ERROR_LINE`: an error names the value, it does not echo a megabyte of it."""
    def cut(m: re.Match[str]) -> str:
        word = m.group(0)
        return f"{word[:MAX_ECHOED // 2]}…{word[-MAX_ECHOED // 4:]} ({len(word)} characters)"

    line = re.sub(rf"\S{{{MAX_ECHOED + 1},}}", cut, message)
    return line if len(line) <= MAX_ERROR_LINE else line[:MAX_ERROR_LINE - 1] + "…"


def _fail(message: str, code: int = 1) -> None:
    typer.echo(f"powerfit: error: {bounded_line(message)}", err=True)
    for text in _AFTER_ERROR:            # (the error first, then what became of the user's files)
        typer.echo(f"powerfit: warning: {text}", err=True)
    _AFTER_ERROR.clear()
    raise typer.Exit(code)


#: warnings about the user's files (:class:`OutputWarning`) a failed command says after its error line
_AFTER_ERROR: list[str] = []


@contextmanager
def _warnings_after_success() -> Iterator[list[str]]:
    """Python warnings raised while a command runs (numpy's "invalid value encountered", a
    library's deprecation), held back: a command that fails says its one line alone, then only
    what concerns the user's files (an :class:`OutputWarning`); one that succeeds says each warning
    once, in one line, when it ends (:func:`_say_warnings`). The filters in force stay (a test
    run's ``error`` still raises)."""
    held: list[str] = []
    _AFTER_ERROR.clear()
    with warnings.catch_warnings(record=True) as caught:
        try:
            yield held
        finally:
            held.extend(dict.fromkeys(bounded_line(f"{w.category.__name__}: {w.message}".replace("\n", " "))
                                      for w in caught))
            _AFTER_ERROR.extend(dict.fromkeys(bounded_line(str(w.message)) for w in caught
                                              if issubclass(w.category, OutputWarning)))


def _say_warnings(held: list[str]) -> None:
    for text in held:
        typer.echo(f"powerfit: warning: {text}", err=True)


def _stdout_gone() -> bool:
    """Whether standard output is a pipe whose reader has closed its end (poll reports an error
    on the write end of such a pipe)."""
    import select

    try:
        poll = select.poll()
        poll.register(sys.stdout.fileno(), select.POLLOUT)
        return any(ev & (select.POLLERR | select.POLLHUP) for _, ev in poll.poll(0))
    except (OSError, ValueError, AttributeError):        # no real stdout (a test's capture), no poll
        return False


def cli_errors(fn: F) -> F:
    """Turn library errors, OS errors, undecodable text and input bombs into one line on stderr and
    exit code 1; Ctrl-C into exit 130."""

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        from powerfit.core.outputs import output_claims
        from powerfit.core.signals import StopFlag, stop_on_signals

        # SIGTERM too raises KeyboardInterrupt, so that `finally` clauses (a robot's stop, temporary
        # outputs removed) run for `kill` as for Ctrl-C; the exit code says which (130 or 143)
        _FINISHED["command"] = False
        _EARLY_SIGNALS.clear()                # (a signal before this call is typer's or main's to report)
        flag = StopFlag()
        returned: list[Any] = []              # the command's result, once it has one
        try:
            with stop_on_signals(flag), output_claims():   # (the outputs it checks stay claimed until it ends)
                try:
                    with _warnings_after_success() as held:
                        returned.append(fn(*args, **kwargs))
                    _say_warnings(held)
                    return returned[0]
                except PowerfitError as err:
                    _fail(str(err).splitlines()[0] if str(err) else type(err).__name__)
                except KeyboardInterrupt as err:
                    _interrupted(flag, str(err))
                except BrokenPipeError as err:
                    if not _stdout_gone():    # another pipe (a subprocess, a socket): an error like any other
                        _fail(f"{err.filename or 'a pipe'}: {err.strerror or 'broken pipe'}; check what it connects to")
                    devnull = os.open(os.devnull, os.O_WRONLY)    # the reader has gone (`| head`): nothing left
                    os.dup2(devnull, sys.stdout.fileno())         # to say to it (as Python's docs on SIGPIPE advise)
                    raise typer.Exit(1) from None
                except OSError as err:        # the disk, permissions, a path under a file: name the file
                    where = err.filename or "a file"
                    _fail(f"{where}: {err.strerror or type(err).__name__}; check the path, its permissions and free space")
                except UnicodeError as err:
                    _fail(f"a text file is not UTF-8 ({err}); re-export it as UTF-8")
                except RecursionError:
                    _fail("an input is nested too deeply to read (a JSON, YAML or expression bomb?); check the file")
                except MemoryError:
                    _fail("out of memory; give smaller inputs (fewer rows, a coarser map resolution)")
                except Exception:
                    if not flag.raised:       # a bug: its traceback is what a developer needs
                        raise
                    # the signal surfaced through a library as another error (a C extension's import
                    # interrupted: "ImportError: initialization failed"): the command was interrupted
                    _interrupted(flag)
                finally:                  # the command has ended and said how: a later signal changes nothing
                    for s in (signal.SIGINT, signal.SIGTERM):
                        signal.signal(s, signal.SIG_IGN)
                    _FINISHED["command"] = True
        except KeyboardInterrupt as late:
            # A signal in the instants outside the `try` (the handlers just installed, or the
            # `finally` not yet ignoring signals): typer would turn it into a silent exit 130.
            # What the command had ended with, if it had, stands: its result, or the exit it had
            # said (the interrupt then replaced that exit mid-flight, which is its __context__).
            for s in (signal.SIGINT, signal.SIGTERM):
                signal.signal(s, signal.SIG_IGN)
            if isinstance(late.__context__, typer.Exit):
                _FINISHED["command"] = True
                raise late.__context__ from None
            if returned or _FINISHED["command"]:
                _FINISHED["command"] = True
                return returned[0] if returned else None
            _interrupted(flag)
        return None

    return wrapper  # type: ignore[return-value]


def _interrupted(flag: StopFlag, kept: str = "") -> None:
    """Say that a signal ended the command (and what it kept, where it says), and exit 128 + its number."""
    code = flag.exit_code if flag.raised else 128 + (_EARLY_SIGNALS[-1] if _EARLY_SIGNALS else signal.SIGINT)
    _FINISHED["command"] = True           # it has ended and said how
    _fail(f"interrupted; {kept}" if kept else "interrupted; outputs already written were kept, none was left "
          "half-written", code)


def interactive() -> bool:
    return sys.stderr.isatty() and not os.environ.get("CI")


@contextmanager
def progress_bar(description: str, total: float | None) -> Iterator[Callable[[float], None]]:
    """A rich progress bar on a terminal; silent in pipes and CI. Yields ``update(completed)``."""
    if not interactive():
        yield lambda _done: None
        return
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    with Progress(TextColumn("{task.description}"), BarColumn(), TextColumn("{task.percentage:>3.0f}%"),
                  TimeElapsedColumn(), TimeRemainingColumn(), transient=True) as prog:
        task = prog.add_task(description, total=total)
        yield lambda done: prog.update(task, completed=done)


@contextmanager
def nav_progress(goal: tuple[float, float] | None = None) -> Iterator[Callable[[float, float, float], None] | None]:
    """A live line on a terminal while a robot drives (its clock, distance to the goal, energy its
    battery sensor measured), redrawn at most four times a second; None in pipes and CI."""
    if not interactive():
        yield None
        return
    import time

    from rich.console import Console

    where = f" to ({goal[0]:g}, {goal[1]:g})" if goal is not None else ""
    with Console(stderr=True).status(f"driving{where}") as status:
        last = [0.0]

        def update(t_s: float, distance_m: float, energy_j: float) -> None:
            now = time.monotonic()
            if now - last[0] >= 0.25:
                last[0] = now
                status.update(f"driving{where}: {t_s:6.1f} s, {distance_m:6.2f} m to go, {energy_j:7.0f} J measured")

        yield update


def version_callback(value: bool) -> None:
    if value:
        typer.echo(f"powerfit {__version__}")
        raise typer.Exit()


@app.callback()
def _root(version: bool = typer.Option(False, "--version", callback=version_callback, is_eager=True,
                                       help="Print the version and exit.")) -> None:
    """Data-driven power models and energy-aware NMPC for differential-drive robots."""


def register() -> typer.Typer:
    """Import the command modules (each registers its commands on import), in pipeline order."""
    from powerfit.cli import bundled, demo, experiment, export, fit, ingest, nav, sim  # noqa: F401

    _placeholders(app)
    return app


def _placeholders(group: typer.Typer) -> None:
    """Give every option a help placeholder a person reads: none on flags (typer would print
    ``<bool>``), a named shape on text options (``X,Y`` rather than ``<str>``)."""
    callbacks = [c.callback for c in group.registered_commands]
    if group.registered_callback is not None:
        callbacks.append(group.registered_callback.callback)
    panels: dict[Any, dict[str, str]] = {}
    for command in group.registered_commands:
        if command.cls in (None, TyperCommand):
            command.cls = _Command
        name = command.name or getattr(command.callback, "__name__", "").removesuffix("_cmd")
        panels[command.callback] = {p: panel for panel, params in PANELS.get(name, {}).items() for p in params}
    for callback in callbacks:
        for name, param in inspect.signature(callback).parameters.items():  # type: ignore[arg-type]
            info = param.default
            if isinstance(info, OptionInfo) and (panel := panels.get(callback, {}).get(name)) is not None:
                info.rich_help_panel = panel
            if not isinstance(info, OptionInfo) or info.metavar is not None:
                continue
            if param.annotation in ("bool", bool):
                info.metavar = ""
            elif name in PLACEHOLDERS:
                info.metavar = PLACEHOLDERS[name]
    for sub in group.registered_groups:
        if sub.typer_instance is not None:
            _placeholders(sub.typer_instance)


def main() -> None:
    """The ``powerfit`` executable: usage errors in the same one-line style as every other error
    (``powerfit: error: …``, exit 2), naming the command's ``--help``.

    On every way out, the mark CPython leaves where a ``KeyboardInterrupt`` passed through an
    ``exec`` of a string is cleared: ``run_eval_code_obj`` (``Python/pythonrun.c``) sets it, and
    under ``python -m`` ``Py_RunMain`` then ends the process by SIGINT after the exit, whatever
    caught the interrupt (scipy.stats builds its methods with ``exec`` while it is imported: a
    ``kill`` then ended ``python -m powerfit ingest`` as -2 instead of 143). The same function
    clears the mark when it starts a new ``exec``, which runs only the constant ``pass``. An
    interrupt that does leave ``main`` sets it again, on its way out of the module."""
    try:
        _main()
    finally:
        exec("pass")


def _main() -> None:
    import signal

    from typer._click.exceptions import UsageError

    early = _EARLY_SIGNALS
    early.clear()
    _FINISHED["command"] = False

    def _before_the_command(signum: int, _frame: Any) -> None:   # a `kill` while still importing
        if _FINISHED["command"]:       # the command's own handlers are gone: its work is done
            return
        early.append(signum)
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, _before_the_command)
    signal.signal(signal.SIGINT, _before_the_command)
    try:
        register()
        command = typer.main.get_command(app)
        code = command.main(prog_name="powerfit", standalone_mode=False)
    except UsageError as err:
        where = err.ctx.command_path if err.ctx is not None else "powerfit"
        message = " ".join(err.format_message().split())
        if message:                         # (none: a bare command group, whose help was just shown)
            typer.echo(f"powerfit: error: {message} (see `{where} --help`)", err=True)
        sys.exit(2)
    except KeyboardInterrupt:              # outside any command (while parsing): nothing was started
        typer.echo("powerfit: error: interrupted before the command started; nothing was written", err=True)
        sys.exit(128 + early[-1] if early else 130)
    if early and not _FINISHED["command"]:   # a signal while typer parsed, which it turns into a silent 130
        typer.echo("powerfit: error: interrupted before the command started; nothing was written", err=True)
        sys.exit(128 + early[-1])
    # The command has ended and said how: a signal during the interpreter's exit (joining threads,
    # atexit) would raise KeyboardInterrupt outside any handler and turn its exit code into -SIGINT.
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    sys.exit(code if isinstance(code, int) else 0)
