"""soldier-deap: evolving close-combat soldier behaviours with DEAP."""

__version__ = "0.1.0"
