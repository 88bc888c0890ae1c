"""Review: plots of runs (and, later, replays and program pictures)."""
