"""Reproducing the paper's tables: techniques and run folders, statistics, the results page."""
