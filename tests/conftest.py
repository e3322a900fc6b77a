"""Shared fixtures: a short simulated teleop session written in every log format, and the CLI
run in this process."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

import pytest
from hypothesis import settings

from powerfit.sim import SimRun, simulate_teleop, write_log
from powerfit.sim.logs import LogFormat

REALDATA = Path(__file__).resolve().parents[2] / "shared" / "realdata"

# Property tests: fresh random examples on a developer's runs (and a database that replays what
# failed); in CI (`.ci/run` sets HYPOTHESIS_PROFILE=ci) the same examples on every run, so that a
# landing is not decided by the draw: a counterexample is found where it can be replayed.
settings.register_profile("ci", derandomize=True, database=None, print_blob=True)
settings.register_profile("dev")
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "dev"))


@pytest.fixture(scope="session")
def realdata() -> Path:
    if not REALDATA.is_dir():
        pytest.skip(f"{REALDATA} is absent (a user's fresh clone); real-recording tests skipped")
    return REALDATA


@pytest.fixture(scope="session")
def realdata_or_none() -> Path | None:
    """``../shared/realdata`` where it exists (a test that can also run without it decides)."""
    return REALDATA if REALDATA.is_dir() else None


@pytest.fixture(scope="session")
def teleop_run() -> SimRun:
    """Two simulated minutes of teleop in the open room (seed 3)."""
    return simulate_teleop(minutes=2.0, seed=3)


@pytest.fixture(scope="session")
def logs(teleop_run: SimRun, tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """The same session as a ROS 1 bag, ROS 2 bags (mcap, sqlite3) and rostopic CSVs."""
    root = tmp_path_factory.mktemp("logs")
    out = {}
    for fmt in LogFormat:
        path = root / (f"session.{fmt.value}" if fmt is LogFormat.bag else f"session_{fmt.value}")
        write_log(teleop_run, path, fmt)
        out[fmt.value] = path
    return out


@pytest.fixture
def powerfit_here(tmp_path: Path) -> Callable[..., tuple[int, str]]:
    """``powerfit ARGS`` run in this process, in ``tmp_path``: (exit code, stderr)."""
    from tests.clirun import here

    def run(*args: str) -> tuple[int, str]:
        r = here(*args, cwd=tmp_path)
        return r.returncode, r.stderr

    return run


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Files that hold a slow test run first. pytest-xdist (``--dist loadfile``) hands whole files
    to the workers as they free up, in this order; a long file left for last (the alphabet put the
    signal and install tests there) holds the run while the other worker idles, and longest
    first is close to the best a greedy schedule does. The order within a file is kept."""
    slow = {item.path for item in items if item.get_closest_marker("slow") is not None}
    items.sort(key=lambda item: item.path not in slow)
