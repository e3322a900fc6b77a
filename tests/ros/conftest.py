"""The ``ros`` fixture: a real roscore for the ROS 1 tests (:mod:`tests.ros.ros1`)."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

from tests.ros.ros1 import roscore


@pytest.fixture()
def ros(tmp_path: Path) -> Iterator[dict[str, str]]:
    """A real roscore on a free port; the environment that points at it."""
    yield from roscore(tmp_path)
