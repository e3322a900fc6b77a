"""RRT* reference paths and the energy-aware NMPC — not implemented yet (issue 6)."""
