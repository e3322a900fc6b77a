"""Fit a power model by symbolic regression (pyoperon by default) — not implemented yet (issue 4)."""
