"""Tests of soldier_deap.review."""
