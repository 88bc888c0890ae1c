"""Evolution: DEAP toolboxes, operators, evaluation, the generational loop, checkpoints."""
