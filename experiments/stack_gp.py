"""Stack GP: the stack primitive set (the paper's results section).

Search settings come from ``--preset`` (default ``strong``, the study's best;
``--preset paper`` for the paper's).

Run as `python experiments/stack_gp.py` or distributed as `python -m scoop experiments/stack_gp.py`.
"""

from soldier_deap.evolution.parallel import exit_status
from soldier_deap.evolution.run import main

if __name__ == "__main__":
    status = main(technique="stack", description=__doc__)
    # SCOOP drops the status and prints SystemExit as a traceback: parallel.exit_status
    exit_status(status)
