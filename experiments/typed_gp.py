"""Typed GP: the typed primitive set (the paper's results section).

Search settings come from ``--preset`` (default ``strong``, the study's best;
``--preset paper`` for the paper's).

Run as `python experiments/typed_gp.py` or distributed as `python -m scoop experiments/typed_gp.py`.
"""

from soldier_deap.evolution.parallel import exit_status
from soldier_deap.evolution.run import main

if __name__ == "__main__":
    status = main(technique="typed", description=__doc__)
    # SCOOP drops the status and prints SystemExit as a traceback: parallel.exit_status
    exit_status(status)
