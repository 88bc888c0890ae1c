"""Tests of the Gymnasium and PettingZoo environments (soldier_deap.envs)."""
