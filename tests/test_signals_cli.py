"""SIGTERM (a scheduler's `kill`) and SIGINT end any command cleanly: exit 128 + signal, one line,
nothing half-written — no partial output, no hidden temporary folder."""

from __future__ import annotations

import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest

from powerfit.core.signals import StopFlag


def _interrupt(args: list[str], cwd: Path, after_s: float, signum: int) -> tuple[int, str]:
    p = subprocess.Popen([sys.executable, "-m", "powerfit", *args], cwd=cwd, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    time.sleep(after_s)
    p.send_signal(signum)
    _, err = p.communicate(timeout=120)
    return p.returncode, err


@pytest.fixture(scope="module")
def long_session(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Twenty simulated minutes as CSV exports: an ingest that a signal finds at work."""
    root = tmp_path_factory.mktemp("long")
    r = subprocess.run([sys.executable, "-m", "powerfit", "simulate", "teleop", "-o", "s", "--format", "csv",
                        "--minutes", "20"], cwd=root, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    return root / "s"


@pytest.mark.slow
@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT])
def test_simulate_and_ingest_leave_nothing_behind(tmp_path: Path, signum: int, long_session: Path) -> None:
    code, err = _interrupt(["simulate", "teleop", "-o", "long.bag", "--minutes", "600"], tmp_path, 4.0, signum)
    assert code == 128 + signum and "interrupted" in err and "Traceback" not in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == []          # neither the bag nor a temporary
    shutil.copytree(long_session, tmp_path / "s")
    code, err = _interrupt(["ingest", "s", "-o", "t.parquet", "--plot", "t.png"], tmp_path, 2.5, signum)
    finished = (tmp_path / "t.parquet").exists() and (tmp_path / "t.png").exists()
    if code == 0 or (code == -signum and finished):      # done, or killed while the interpreter was exiting
        pytest.skip("ingest finished before the signal on this machine")
    assert code == 128 + signum and "Traceback" not in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s"]


@pytest.fixture
def signal_handlers():
    """The handlers as they were: the code under test ignores signals once a command has ended."""
    saved = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    yield
    for s, h in saved.items():
        signal.signal(s, h)


def _signal_at_entry(flag: StopFlag) -> Iterator[StopFlag]:
    flag.signum = signal.SIGTERM       # as the handler does, in the instant before the command's `try`
    raise KeyboardInterrupt
    yield flag


def _signal_at_exit(flag: StopFlag) -> Iterator[StopFlag]:
    yield flag
    raise KeyboardInterrupt            # a signal after the command ended, before the handlers went


def _signal_while_ending(flag: StopFlag) -> Iterator[StopFlag]:
    try:
        yield flag
    finally:
        raise KeyboardInterrupt        # a signal while the command's own exit is on its way out


@pytest.mark.parametrize("window", [_signal_at_entry, _signal_at_exit, _signal_while_ending])
@pytest.mark.parametrize("fails", [False, True])
def test_a_signal_in_the_instants_around_a_command_is_reported_by_what_was_done(
        window: Callable[[StopFlag], Iterator[StopFlag]], fails: bool, monkeypatch: pytest.MonkeyPatch,
        capsys: pytest.CaptureFixture[str], signal_handlers: None) -> None:
    import typer

    from powerfit.cli._app import cli_errors
    from powerfit.core import signals
    from powerfit.core.errors import PowerfitError

    monkeypatch.setattr(signals, "stop_on_signals", contextmanager(window))
    ran = []

    def work() -> int:
        ran.append(True)
        if fails:
            raise PowerfitError("bad option")
        return 7

    command = cli_errors(work)
    if window is _signal_at_entry:                  # nothing ran: the signal's exit code, one line
        with pytest.raises(typer.Exit) as exc:
            command()
        assert exc.value.exit_code == 128 + signal.SIGTERM and not ran
        assert capsys.readouterr().err.startswith("powerfit: error: interrupted")
    elif fails:                                     # the failure it had said stands, said once
        with pytest.raises(typer.Exit) as exc:
            command()
        assert exc.value.exit_code == 1 and capsys.readouterr().err == "powerfit: error: bad option\n"
    else:                                           # the work was done: a success, said nothing of
        assert command() == 7
        assert ran and capsys.readouterr().err == ""


def test_a_signal_while_typer_parses_keeps_its_exit_code(monkeypatch: pytest.MonkeyPatch,
                                                         capsys: pytest.CaptureFixture[str],
                                                         signal_handlers: None) -> None:
    """Typer turns a KeyboardInterrupt during parsing into a silent exit 130, whatever the signal."""
    import os

    import typer

    from powerfit.cli import _app

    class Parsing:
        def main(self, **_kwargs: object) -> int:
            try:
                os.kill(os.getpid(), signal.SIGTERM)
                time.sleep(5)
            except KeyboardInterrupt:
                return 130                           # what typer's `main` returns
            return 0

    monkeypatch.setattr(_app, "register", lambda: _app.app)
    monkeypatch.setattr(typer.main, "get_command", lambda _app: Parsing())
    with pytest.raises(SystemExit) as exc:
        _app.main()
    assert exc.value.code == 128 + signal.SIGTERM
    assert capsys.readouterr().err.startswith("powerfit: error: interrupted before the command started")


def test_an_interrupt_through_exec_of_a_string_still_exits_128_plus_the_signal(tmp_path: Path) -> None:
    """A signal landing while a library runs ``exec(str)`` (scipy.stats does, as it is imported):
    under ``python -m`` CPython would end the process by SIGINT after our exit 143."""
    (tmp_path / "exec_interrupted.py").write_text(
        "import powerfit.ingest.inspect as inspect_module\n"
        "def reader(*_args, **_kwargs):\n"
        "    exec('import os, signal, time\\nos.kill(os.getpid(), signal.SIGTERM)\\ntime.sleep(30)')\n"
        "inspect_module.inspect_log = reader\n"
        "from powerfit.cli import main\n"
        "main()\n")
    r = subprocess.run([sys.executable, "-m", "exec_interrupted", "inspect", "x.bag"], cwd=tmp_path,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 128 + signal.SIGTERM, (r.returncode, r.stderr)
    assert r.stderr.startswith("powerfit: error: interrupted") and "Traceback" not in r.stderr


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_while_the_executable_imports_is_one_line(tmp_path: Path, signum: int) -> None:
    """Importing the command line takes a third of a second; a signal then gives the same line and
    exit code as later (its handlers are set before anything heavy is imported: powerfit._entry),
    not a KeyboardInterrupt traceback and exit -2."""
    import subprocess
    import sys
    import time

    for delay in (0.1, 0.2):
        p = subprocess.Popen([sys.executable, "-c", "import time; t = time.monotonic(); "
                              "from powerfit._entry import main; print(time.monotonic() - t, flush=True); "
                              "import sys; sys.argv = ['powerfit', 'nav', '-o', 'run']; main()"],
                             cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        time.sleep(delay)
        p.send_signal(signum)
        _, err = p.communicate(timeout=60)
        assert p.returncode == 128 + signum and "Traceback" not in err, err
        assert err == "powerfit: error: interrupted before the command started; nothing was written\n", err
        assert not (tmp_path / "run").exists()


def test_a_signal_that_surfaces_as_another_error_is_an_interrupt(signal_handlers, capsys) -> None:
    """A signal inside a C extension's import comes out as "ImportError: initialization failed": the
    command was interrupted, and says so in one line, not with a traceback."""
    import os

    import typer

    from powerfit.cli._app import cli_errors

    @cli_errors
    def command() -> None:
        try:
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(1.0)
        except KeyboardInterrupt:
            raise ImportError("initialization failed") from None

    with pytest.raises(typer.Exit) as done:
        command()
    assert done.value.exit_code == 128 + signal.SIGTERM
    err = capsys.readouterr().err
    assert "interrupted" in err and "Traceback" not in err and err.count("\n") == 1
