"""Programs: the primitive sets and behaviour lines."""
