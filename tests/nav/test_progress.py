"""nav reports its progress each period: the robot's clock, its distance to the goal, the energy its
battery sensor measured; on a terminal the CLI draws it as a live line."""

from __future__ import annotations

import numpy as np
import pytest

from powerfit.mission import NavRequest, navigate


def test_progress_follows_the_drive_to_its_end() -> None:
    seen: list[tuple[float, float, float]] = []
    out = navigate(NavRequest(world="open_room", start=(-1.0, -1.0, 0.0), goal=(1.0, 0.5), profile="fast"),
                   progress=lambda t, d, e: seen.append((t, d, e)))
    assert out.summary["success"]
    log = out.result.log
    t, d, e = (np.array(x) for x in zip(*seen, strict=True))
    assert len(seen) == len(log)                                        # once a period
    assert np.all(np.diff(t) > 0) and np.all(np.diff(e) > 0)           # the clock and the energy only grow
    assert d[0] > 2.0 and d[-1] < 0.2                                   # from 2.5 m away to the goal
    # the energy is the battery sensor's, as the log records it each period
    period = out.summary["control_period_s"]
    assert e[-1] == pytest.approx(float(log["power_measured_w"].sum() * period), rel=1e-6)
