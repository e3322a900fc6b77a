"""The ``ros`` fixture: a real roscore for the ROS 1 tests (:mod:`tests.ros.ros1`); ``ros2``: a DDS
domain of its own for the ROS 2 tests (:mod:`tests.ros.ros2`)."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

from tests.ros.ros1 import roscore
from tests.ros.ros2 import domain_env


@pytest.fixture()
def ros(tmp_path: Path) -> Iterator[dict[str, str]]:
    """A real roscore on a free port; the environment that points at it."""
    yield from roscore(tmp_path)


@pytest.fixture()
def ros2(tmp_path: Path) -> Iterator[dict[str, str]]:
    """The environment of a DDS domain no test beside this one uses; what is spawned in it is killed after."""
    yield from domain_env(tmp_path)
