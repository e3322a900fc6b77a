"""Two writers of one output at once (#38): the second is refused before it does any work, saying
who holds it, and the first's output is whole; a claim left by a killed writer is taken over."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from powerfit.core.errors import OutputExistsError
from powerfit.core.outputs import CLAIM_SUFFIX, atomic_write_text, claim, output_claims, release


def _start(*args: str, cwd: Path) -> subprocess.Popen[str]:
    """In a session of its own: an experiment's workers are killed with it."""
    return subprocess.Popen([sys.executable, "-m", "powerfit", *args], cwd=cwd, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)


def _claimed(output: Path, first: subprocess.Popen[str], timeout: float = 60) -> None:
    claim_file = output.parent / f".{output.name}{CLAIM_SUFFIX}"
    deadline = time.monotonic() + timeout
    while not claim_file.exists():
        assert first.poll() is None, first.communicate()
        assert time.monotonic() < deadline, "the first writer never claimed its output"
        time.sleep(0.05)
    assert claim_file.read_text().strip() == str(first.pid)


@pytest.fixture()
def table(tmp_path: Path) -> Path:
    from powerfit.ingest import ingest
    from powerfit.sim import simulate_teleop, write_log

    write_log(simulate_teleop(minutes=2.0, seed=1), tmp_path / "s.bag", "bag")
    ingest([tmp_path / "s.bag"]).write(tmp_path / "t.parquet")
    return tmp_path / "t.parquet"


@pytest.mark.slow
@pytest.mark.parametrize("cmd", ["fit", "nav", "ingest", "experiment"])
def test_a_second_writer_is_refused_while_the_first_runs(tmp_path: Path, table: Path, cmd: str) -> None:
    out = tmp_path / {"fit": "m.json", "nav": "run", "ingest": "t2.parquet", "experiment": "rep"}[cmd]
    args = {"fit": ["fit", "t.parquet", "-o", "m.json", "--budget", "4"],
            "nav": ["nav", "--world", "thesis_config1", "-o", "run", "--no-power"],
            "ingest": ["ingest", "s.bag", "-o", "t2.parquet"],
            "experiment": ["experiment", "thesis", "-o", "rep", "--runs", "1", "--configs", "1", "--profile", "fast",
                           "--workers", "1"]}[cmd]
    first = _start(*args, cwd=tmp_path)
    try:
        _claimed(out, first)
        second = subprocess.run([sys.executable, "-m", "powerfit", *args], cwd=tmp_path, capture_output=True,
                                text=True, timeout=120)
        assert second.returncode == 1 and len(second.stderr.strip().splitlines()) == 1, second.stderr
        if "output exists" in second.stderr:     # a quick first writer had written it (and was still exiting)
            assert out.exists(), second.stderr
        else:
            assert f"another powerfit (pid {first.pid}) is writing it now" in second.stderr, second.stderr
        if cmd == "experiment":       # the first would run for a minute: enough that it was not disturbed
            os.killpg(first.pid, signal.SIGKILL)
            first.communicate(timeout=60)
            return
        _, err = first.communicate(timeout=300)
        assert first.returncode == 0, err
    finally:
        if first.poll() is None:
            os.killpg(first.pid, signal.SIGKILL)
            first.communicate()
    assert out.exists() and not (out.parent / f".{out.name}{CLAIM_SUFFIX}").exists()
    if cmd == "fit":
        assert json.loads(out.read_text())["front"]          # whole, the winner's
    if cmd == "nav":
        assert json.loads((out / "summary.json").read_text())["success"]


def test_a_claim_is_exclusive_across_processes_and_released(tmp_path: Path) -> None:
    out = tmp_path / "x.txt"
    claim(out)
    try:
        code = ("import sys; from powerfit.core.outputs import atomic_write_text; "
                f"atomic_write_text(__import__('pathlib').Path({str(out)!r}), 'theirs')")
        r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
        assert r.returncode != 0 and f"another powerfit (pid {os.getpid()}) is writing it now" in r.stderr
        atomic_write_text(out, "mine")                   # its holder writes (the claim is re-entrant)
    finally:
        release(out)
    assert out.read_text() == "mine" and not (tmp_path / f".x.txt{CLAIM_SUFFIX}").exists()


def test_a_dead_writers_claim_is_taken_over(tmp_path: Path) -> None:
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    (tmp_path / f".x.txt{CLAIM_SUFFIX}").write_text(dead.stdout)       # a writer killed with -9 left it
    atomic_write_text(tmp_path / "x.txt", "after")
    assert (tmp_path / "x.txt").read_text() == "after" and not (tmp_path / f".x.txt{CLAIM_SUFFIX}").exists()


def test_a_commands_claims_end_with_it(tmp_path: Path) -> None:
    from powerfit.core.outputs import check_outputs

    with output_claims():
        check_outputs([tmp_path / "a.json", tmp_path / "b.png"], force=False)
        assert (tmp_path / f".a.json{CLAIM_SUFFIX}").exists() and (tmp_path / f".b.png{CLAIM_SUFFIX}").exists()
    assert not list(tmp_path.iterdir())
    check_outputs([tmp_path / "a.json"], force=False)     # outside a command: checked, not claimed
    assert not list(tmp_path.iterdir())
    with pytest.raises(OutputExistsError):
        claim_elsewhere = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(30)"])
        try:
            (tmp_path / f".c{CLAIM_SUFFIX}").write_text(f"{claim_elsewhere.pid}\n")   # a live holder
            claim(tmp_path / "c")
        finally:
            claim_elsewhere.kill()
            claim_elsewhere.wait()
