"""Resampling: energy preserved, stamps monotonic, commands held, gaps split segments."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from powerfit.ingest.resample import Series, clean, find_segments, grid_for, resample_hold, resample_mean


@settings(max_examples=60, deadline=None)
@given(rate_src=st.floats(12, 250), rate_grid=st.sampled_from([2.0, 5.0, 10.0]),
       freq=st.floats(0.01, 0.5), jitter=st.floats(0, 0.3), seed=st.integers(0, 10_000))
def test_energy_integral_preserved(rate_src: float, rate_grid: float, freq: float, jitter: float, seed: int) -> None:
    rng = np.random.default_rng(seed)
    dt = 1 / rate_src
    t = np.cumsum(np.full(int(120 * rate_src), dt) * (1 + jitter * (rng.random(int(120 * rate_src)) - 0.5)))
    p = 6.5 + 1.2 * np.sin(2 * np.pi * freq * t) + 0.3 * np.cos(2 * np.pi * 0.37 * freq * t)
    g = grid_for(t[0], t[-1], rate_grid)
    y = resample_mean(Series(t, p), g, rate_grid)
    lo, hi = g[0] - 0.5 / rate_grid, g[-1] + 0.5 / rate_grid
    inside = (t >= lo) & (t <= hi)
    exact = np.trapezoid(p[inside], t[inside])
    assert y.sum() / rate_grid == pytest.approx(exact, rel=0.005)
    assert np.all(np.diff(g) > 0)


def test_upsampling_interpolates() -> None:
    t = np.arange(0, 10, 0.5)
    g = grid_for(0, 9.5, 10.0)
    y = resample_mean(Series(t, 2 * t), g, 10.0)
    assert np.allclose(y, 2 * g)


def test_commands_are_held() -> None:
    s = Series(np.array([0.0, 1.0, 3.0]), np.array([0.1, 0.2, 0.0]))
    g = np.array([-0.5, 0.0, 0.5, 1.0, 2.9, 3.0, 4.0])
    assert resample_hold(s, g).tolist() == [0.0, 0.1, 0.1, 0.2, 0.2, 0.0, 0.0]


def test_gaps_split_segments() -> None:
    a = Series(np.concatenate([np.arange(0, 10, 0.1), np.arange(12, 20, 0.1)]), np.zeros(180))
    b = Series(np.arange(0, 20, 0.05), np.zeros(400))
    segs = find_segments([a, b], 0.0, 19.9, 0.5)
    assert len(segs) == 2
    assert segs[0][1] == pytest.approx(9.9) and segs[1][0] == pytest.approx(12.0)


def test_clean_sorts_dedups_and_counts_nan() -> None:
    warnings: list[str] = []
    t = np.array([0.0, 0.2, 0.1, 0.3, 0.3, 0.4, 0.5])
    y = np.array([1.0, 3.0, 2.0, 4.0, 6.0, np.nan, 7.0])
    s = clean(t, y, "/x", warnings)
    assert s.t.tolist() == [0.0, 0.1, 0.2, 0.3, 0.5]
    assert s.y.tolist() == [1.0, 2.0, 3.0, 5.0, 7.0]
    joined = " ".join(warnings)
    assert "dropped 1 of 7" in joined and "backwards" in joined and "duplicate" in joined


@settings(max_examples=30, deadline=None)
@given(st.lists(st.floats(0, 100, allow_nan=False), min_size=3, max_size=60))
def test_clean_output_is_strictly_increasing(times: list[float]) -> None:
    from powerfit.core.errors import IngestError

    t = np.array(times)
    if np.any(np.diff(t) < -1.0):               # a clock that jumps back: two recordings, refused
        with pytest.raises(IngestError, match="jumps back"):
            clean(t, np.ones(len(t)), "/p", [])
        return
    s = clean(t, np.ones(len(t)), "/p", [])
    assert np.all(np.diff(s.t) > 0)
