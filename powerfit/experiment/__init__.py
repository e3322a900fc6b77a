"""Reproduce the thesis's chapter-4 comparisons — not implemented yet (issue 8)."""
