"""Export a power model as CasADi code in physical units — not implemented yet (issue 5)."""
